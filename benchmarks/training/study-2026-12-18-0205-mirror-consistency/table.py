"""The study's table and curves: every scored checkpoint of both arms, the bundled model, the finals and the
weight means (the pose-only study's table rows), and each arm's temporal loss and mirror term (log.jsonl), as
the mean of the logged values over each 1000 steps.

    python table.py RUNS_DIR TABLE.md CURVE.md    (RUNS_DIR: track/, eval/ and logs/ as in this folder, or the runs' folder)
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
POSE_ONLY = HERE.parent / "study-2026-12-17-2320-pose-only"  # its bundled/ scores and its row format
_spec = importlib.util.spec_from_file_location("pose_only_table", POSE_ONLY / "table.py")
pose_only = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pose_only)

ARMS = ("c0", "m05")
STEPS = 7500


def main() -> None:
    runs, out_md, out_curve = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
    head = ["| candidate | pooled t_err % (13 drives) | held-out t_err % / ATE m / step r / length x | "
            "12 seed-1 drives t_err % | heldout-wide t_err % | heldout-close t_err % | samples/sequence length x (ATE m) |",
            "|---|---|---|---|---|---|---|"]
    lines = list(head)
    for variant in ("one", "both"):
        if variant == "both":
            lines += ["", "With `--mirror-average --both-directions`:", "", *head]
        lines.append(pose_only.row("bundled", pose_only.summary(POSE_ONLY / "bundled" / "pose.json", variant)))
        for arm in ARMS:
            if variant == "one":
                for step in range(1000, STEPS, 1000):
                    s = pose_only.summary(runs / "track" / f"{arm}-{step}" / "pose.json")
                    if s:
                        lines.append(pose_only.row(f"{arm} step {step}", s))
            for cand, label in (("final", f"final ({STEPS})"), ("mean", "mean of 6500, 7000, 7500")):
                s = pose_only.summary(runs / "eval" / f"{arm}-{cand}" / "pose.json", variant)
                if s:
                    lines.append(pose_only.row(f"{arm} {label}", s))
    out_md.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))

    curve = ["| steps | c0 temporal loss | m05 temporal loss | m05 mirror term |", "|---|---|---|---|"]
    logs = {}
    for arm in ARMS:
        path = runs / "logs" / f"{arm}.log.jsonl"  # the study folder's copy, else the run folder's own
        logs[arm] = [json.loads(line) for line in (path if path.is_file() else runs / arm / "log.jsonl")
                     .read_text().splitlines()]

    def mean(arm: str, key: str, lo: int) -> str:
        vals = [r[key] for r in logs[arm] if key in r and lo < r["step"] <= lo + 1000]
        return f"{np.mean(vals):.4f}" if vals else "-"

    for lo in range(0, STEPS, 1000):
        curve.append(f"| {lo + 1}-{min(lo + 1000, STEPS)} | {mean('c0', 'temporal', lo)} | {mean('m05', 'temporal', lo)} | "
                     f"{mean('m05', 'mirror', lo)} |")
    out_curve.write_text("\n".join(curve) + "\n", encoding="utf-8")
    print("\n".join(curve))


if __name__ == "__main__":
    main()
