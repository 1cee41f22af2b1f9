"""Validation curves of training runs side by side (the width sweep of benchmarks/training.md).

Usage: python benchmarks/sweep_curves.py RUN_DIR [RUN_DIR ...]

Reads each run's ``log.jsonl`` and prints, per validation, the step, the minutes of training
steps up to it (summed from the logged images/s of each 50-step interval: validation,
checkpoints and start-up are not counted) and the validation metrics (abs_rel, rmse, d1).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def curve(run: Path) -> list[tuple[int, float, dict]]:
    minutes, last_step, rows = 0.0, 0, []
    batch = None
    for line in (run / "log.jsonl").read_text().splitlines():
        rec = json.loads(line)
        if "val" in rec:
            rows.append((rec["step"], minutes, rec["val"]))
        elif rec.get("images_per_s"):
            if batch is None:
                batch = 4
            steps = rec["step"] - last_step
            if rec["images_per_s"] > 0 and last_step > 0:
                minutes += steps * batch / rec["images_per_s"] / 60
            last_step = rec["step"]
    return rows


def main() -> None:
    runs = [Path(p) for p in sys.argv[1:]]
    print("| run | step | training minutes | val Abs Rel | val RMSE m | val d<1.25 |")
    print("|---|---|---|---|---|---|")
    for run in runs:
        for step, minutes, val in curve(run):
            print(f"| {run.name} | {step} | {minutes:.1f} | {val['abs_rel']:.3f} | {val['rmse']:.2f} | {val['d1']:.3f} |")


if __name__ == "__main__":
    main()
