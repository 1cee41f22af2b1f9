"""Markdown tables of a held-out evaluation folder (models/eval_default.sh's JSON files).

Usage: python benchmarks/eval_tables.py EVAL_DIR [--label NAME]

Prints the depth table (each held-out set: the model and the training set's row-mean depth) and the
pose table (each drive: the model, constant speed at the training median step, standing still),
with the mean over the drives of each set.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path


def _load(path: Path) -> dict:
    return json.loads(path.read_text())


def _fmt(v: float, digits: int = 3) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("eval_dir", type=Path)
    ap.add_argument("--label", default="model")
    args = ap.parse_args()
    d = args.eval_dir
    print(f"A summary, not a raw output: built by benchmarks/eval_tables.py from the JSON files of {args.eval_dir}.")
    print()
    print("| set | predictor | Abs Rel | Sq Rel | RMSE m | RMSE log | d<1.25 | d<1.25^2 | d<1.25^3 |")
    print("|---|---|---|---|---|---|---|---|---|")
    for s in ("heldout", "heldout-wide"):
        for name, f in ((args.label, f"depth_{s}.json"), ("row-mean depth", f"depth_{s}_rowmean.json")):
            if (d / f).is_file():
                m = _load(d / f)
                print(f"| {s} ({m['num_images']} images) | {name} | {_fmt(m['abs_rel'])} | {_fmt(m['sq_rel'])} | "
                      f"{_fmt(m['rmse'], 2)} | {_fmt(m['rmse_log'])} | {_fmt(m['d1'])} | {_fmt(m['d2'])} | {_fmt(m['d3'])} |")
    print()
    keys = [("ate_snippet_m", 3), ("ate_snippet_sfm_m", 3), ("ate_se3_rmse_m", 2), ("rpe_trans_rmse_m", 3),
            ("t_err_pct", 1), ("r_err_deg_per_100m", 1), ("step_corr", 2), ("length_ratio", 3)]
    print("| drive | predictor | length m | ATE snip m | ATE win m | ATE SE3 m | RPE t m | t_err % | r_err deg/100m "
          "| step r | length x |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for s in ("heldout", "heldout-wide"):
        seqs = sorted(p.stem.split("_")[-1] for p in d.glob(f"pose_{s}_??.json"))
        for who, suffix in ((args.label, ""), ("constant speed", "_constant_speed"), ("zero motion", "_zero_motion")):
            rows = []
            for seq in seqs:
                f = d / f"pose_{s}_{seq}{suffix}.json"
                if not f.is_file():
                    continue
                m = _load(f)
                per = m["sequences"][next(iter(m["sequences"]))] if "sequences" in m else m
                rows.append(per)
                print(f"| {s} {seq} | {who} | {_fmt(per['length_m'], 1)} | " +
                      " | ".join(_fmt(per.get(k), n) for k, n in keys) + " |")
            if len(rows) > 1:
                mean = {k: sum(float("nan") if r.get(k) is None else r[k] for r in rows) / len(rows) for k, _ in keys}
                print(f"| {s} mean | {who} | {_fmt(sum(r['length_m'] for r in rows) / len(rows), 1)} | " +
                      " | ".join(_fmt(mean[k], n) for k, n in keys) + " |")


if __name__ == "__main__":
    main()
