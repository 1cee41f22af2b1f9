"""Validation curves of training runs side by side (the width sweep of benchmarks/training.md).

Usage: python benchmarks/sweep_curves.py [--batch N] RUN_DIR [RUN_DIR ...]

Reads each run's ``log.jsonl`` (``undemon.train.run_log``) and prints, per validation, the step,
the minutes of training steps up to it (summed from the logged images/s of each logged interval:
the first step's start-up, validation and checkpoints are not counted) and the validation metrics
(abs_rel, rmse, d1). The images per step come from the log; ``--batch N`` gives them for a log
written before the trainer recorded them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from undemon.train.run_log import read_run_log


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR")
    parser.add_argument("--batch", type=int, default=None,
                        help="images per step (batch size x processes) of logs that do not record them")
    args = parser.parse_args()
    logs = []
    for run in args.runs:
        try:
            logs.append((run, read_run_log(run / "log.jsonl", args.batch)))
        except (OSError, ValueError) as exc:
            sys.exit(f"error: {exc} (--batch N)")
    print("| run | step | training minutes | val Abs Rel | val RMSE m | val d<1.25 |")
    print("|---|---|---|---|---|---|")
    for run, log in logs:
        for v in log.validations:
            m = v.metrics
            print(f"| {run.name} | {v.step} | {v.minutes:.1f} | {m['abs_rel']:.3f} | {m['rmse']:.2f} | {m['d1']:.3f} |")

if __name__ == "__main__":
    main()
