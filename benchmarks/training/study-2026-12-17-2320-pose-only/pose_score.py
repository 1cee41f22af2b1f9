"""A model folder's odometry on the held-out drive sets, one run and with both test-time flags.

For each set (NAME=ROOT:DRIVES, ROOT a KITTI odometry root with sequences/NN and poses/NN.txt) and
each variant (one: plain; both: --mirror-average --both-directions; the others: see VARIANTS), one ``undemon-eval pose
--seq-dir`` call (the real CLI) per drive. Prints per drive and per set: t_err (%),
snippet ATE (m), step correlation, path length ratio; and the mean t_err over every drive of the
pooled sets that has one (a drive shorter than the shortest t_err segment has none). Writes every drive's metrics to --json.

    python pose_score.py --model models/default --json out.json --set heldout=/work/data4/heldout:00,01,02
"""

from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

VARIANTS = {"one": [], "both": ["--mirror-average", "--both-directions"],
            "directions": ["--both-directions"], "centred": ["--centre-principal-point"],
            "centred-directions": ["--centre-principal-point", "--both-directions"],
            "centred-both": ["--centre-principal-point", "--mirror-average", "--both-directions"]}
KEYS = ("t_err_pct", "ate_snippet_m", "step_corr", "length_ratio")


def drive_metrics(model: str, seq_dir: Path, gt: Path, flags: list[str]) -> dict:
    """One drive's metrics from ``undemon-eval pose --seq-dir``."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "pose.json"
        subprocess.run(["undemon-eval", "pose", "--model", model, "--snippet", "3", "--gt", str(gt),
                        "--seq-dir", str(seq_dir), *flags, "--json", str(out)], capture_output=True, text=True,
                       check=True)
        summary = json.loads(out.read_text(encoding="utf-8"))
    return {k: summary[k] for k in KEYS}


def set_metrics(model: str, root: Path, drives: list[str], flags: list[str]) -> dict[str, dict]:
    """Per-drive metrics of an odometry root's drives (sequences/NN, poses/NN.txt)."""
    return {d: drive_metrics(model, root / "sequences" / d, root / "poses" / f"{d}.txt", flags) for d in drives}


def _mean(values: list) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.mean(kept)) if kept else None


def _fmt(value: float | None, spec: str) -> str:
    return format(value, spec) if value is not None else "n/a"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True)
    parser.add_argument("--set", action="append", required=True, help="NAME=ROOT:DRIVES")
    parser.add_argument("--seq", action="append", default=[], help="NAME=SEQ_DIR:GT_FILE (one more drive)")
    parser.add_argument("--variant", action="append", choices=sorted(VARIANTS), default=None)
    parser.add_argument("--json", required=True)
    parser.add_argument("--pool", action="append", default=None, help="a set whose drives join the pooled mean "
                        "[every --set]")
    args = parser.parse_args()
    pooled = args.pool or [spec.split("=", 1)[0] for spec in args.set]
    result: dict = {"model": args.model, "variants": {}}
    print(f"model {args.model}")
    for variant in args.variant or ["one", "both"]:
        rows: dict = {}
        for spec in args.set:
            name, rest = spec.split("=", 1)
            root, drives = rest.rsplit(":", 1)
            rows[name] = set_metrics(args.model, Path(root), drives.split(","), VARIANTS[variant])
        for spec in args.seq:
            name, rest = spec.split("=", 1)
            seq_dir, gt = rest.rsplit(":", 1)
            rows[name] = {"seq": drive_metrics(args.model, Path(seq_dir), Path(gt), VARIANTS[variant])}
        result["variants"][variant] = rows
        print(f"variant {variant} {' '.join(VARIANTS[variant])}")
        print("set            drive  t_err %  ATE snip m  step r  length x")
        every = []  # the drives of the pooled sets
        for name, drives in rows.items():
            for drive, m in drives.items():
                if name in pooled:
                    every.append(m)
                print(f"{name:14} {drive:>5}  {_fmt(m['t_err_pct'], '7.2f'):>7}  {m['ate_snippet_m']:10.4f}"
                      f"  {m['step_corr']:6.3f}  {m['length_ratio']:8.3f}")
            ms = list(drives.values())
            print(f"{name:14}  mean  {_fmt(_mean([m['t_err_pct'] for m in ms]), '7.2f'):>7}"
                  f"  {np.mean([m['ate_snippet_m'] for m in ms]):10.4f}  {np.mean([m['step_corr'] for m in ms]):6.3f}"
                  f"  {np.mean([m['length_ratio'] for m in ms]):8.3f}")
        print(f"pooled ({', '.join(pooled)}) mean t_err {_fmt(_mean([m['t_err_pct'] for m in every]), '.2f')}% over "
              f"{sum(m['t_err_pct'] is not None for m in every)} of {len(every)} drives")
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
