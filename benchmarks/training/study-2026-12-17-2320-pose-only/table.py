"""The study's table and curves: every scored checkpoint of both arms (pose.json of score_pose.sh), the
bundled model, the finals and the weight means; and each arm's temporal loss (log.jsonl), as the mean of
its logged values over each 1000 steps.

    python table.py RUNS_DIR TABLE.md CURVE.md    (RUNS_DIR: track/, eval/ and logs/ as in this folder, or the runs' folder)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


def summary(pose_json: Path, variant: str = "one") -> dict | None:
    """Pooled t_err (heldout + heldout-s1 drives that have one) and the per-set means."""
    if not pose_json.is_file():
        return None
    rows = json.loads(pose_json.read_text())["variants"].get(variant)
    if rows is None:
        return None
    pooled = [m["t_err_pct"] for s in ("heldout", "heldout-s1") for m in rows[s].values() if m["t_err_pct"] is not None]
    out = {"pooled": float(np.mean(pooled))}
    for s, drives in rows.items():
        ms = list(drives.values())
        errs = [m["t_err_pct"] for m in ms if m["t_err_pct"] is not None]
        out[s] = {"t_err": float(np.mean(errs)) if errs else None,
                  "ate": float(np.mean([m["ate_snippet_m"] for m in ms])),
                  "r": float(np.mean([m["step_corr"] for m in ms])),
                  "length": float(np.mean([m["length_ratio"] for m in ms]))}
    return out


def row(name: str, s: dict) -> str:
    h, w, c, x = s["heldout"], s["heldout-wide"], s["heldout-close"], s["samples"]
    return (f"| {name} | {s['pooled']:.2f} | {h['t_err']:.2f} / {h['ate']:.4f} / {h['r']:.3f} / {h['length']:.3f} | "
            f"{s['heldout-s1']['t_err']:.2f} | {w['t_err']:.2f} | {c['t_err']:.2f} | {x['length']:.3f} ({x['ate']:.4f}) |")


def main() -> None:
    runs, out_md, out_curve = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    here = Path(__file__).resolve().parent
    lines = ["| candidate | pooled t_err % (13 drives) | held-out t_err % / ATE m / step r / length x | "
             "12 seed-1 drives t_err % | heldout-wide t_err % | heldout-close t_err % | samples/sequence length x (ATE m) |",
             "|---|---|---|---|---|---|---|"]
    for variant in ("one", "both"):
        if variant == "both":
            lines += ["", "With `--mirror-average --both-directions`:", "", *lines[:2]]
        bundled = summary(here / "bundled" / "pose.json", variant)
        lines.append(row("bundled", bundled))
        for arm in ("c", "p"):
            if variant == "one":
                for step in range(1000, 9000, 1000):
                    s = summary(runs / "track" / f"{arm}-{step}" / "pose.json")
                    if s:
                        lines.append(row(f"{arm} step {step}", s))
            for cand in ("final", "mean"):
                s = summary(runs / "eval" / f"{arm}-{cand}" / "pose.json", variant)
                if s:
                    lines.append(row(f"{arm} {'final (9000)' if cand == 'final' else 'mean of 8000, 8500, 9000'}", s))
    out_md.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))

    curve = ["| steps | " + " | ".join(f"arm {arm} temporal loss" for arm in ("c", "p")) + " |", "|---|---|---|"]
    logs = {}
    for arm in ("c", "p"):
        path = runs / "logs" / f"{arm}.log.jsonl"  # the study folder's copy, else the run folder's own
        log = [json.loads(line) for line in (path if path.is_file() else runs / arm / "log.jsonl").read_text().splitlines()]
        logs[arm] = [(r["step"], r["temporal"]) for r in log if "temporal" in r]
    for lo in range(0, 9000, 1000):
        means = [np.mean([t for st, t in logs[arm] if lo < st <= lo + 1000]) for arm in ("c", "p")]
        curve.append(f"| {lo + 1}-{lo + 1000} | {means[0]:.4f} | {means[1]:.4f} |")
    out_curve.write_text("\n".join(curve) + "\n", encoding="utf-8")
    print("\n".join(curve))


if __name__ == "__main__":
    main()
