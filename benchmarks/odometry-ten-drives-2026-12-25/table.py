"""The table of run.sh's outputs: per model, the mean t_err (%) over the drives that have one (the KITTI devkit's
segments need a trajectory longer than 100 m) and its range, the mean snippet ATE (m) and path length ratio over
every drive, and the mean t_err over the three drives of the lowest index that have one.

    python table.py OUT
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/, for probe_modules
from probe_modules import load_module

#: the lanes study's odometry-curve table: its reader of one drive's pose JSON
CURVE = load_module(Path(__file__).resolve().parents[1] / "training" / "study-2026-12-25-lanes" /
                    "odometry_curve_table.py", "odometry_curve_table")
metrics = CURVE.metrics


def main() -> None:
    out = Path(sys.argv[1])
    print("| model | drives (with t_err) | mean t_err % | t_err range % | mean t_err of the first three with one % "
          "| mean snippet ATE m | mean path x |")
    print("|---|---|---|---|---|---|---|")
    for folder in sorted(p for p in out.iterdir() if (p / "done").is_file()):
        rows = [metrics(f) for f in sorted(folder.glob("pose_*.json"))]
        t = [r["t_err_pct"] for r in rows if r["t_err_pct"] is not None]
        print(f"| {folder.name} | {len(rows)} ({len(t)}) | {sum(t) / len(t):.2f} | {min(t):.2f}-{max(t):.2f} | "
              f"{sum(t[:3]) / 3:.2f} | {sum(r['ate_snippet_m'] for r in rows) / len(rows):.4f} | "
              f"{sum(r['length_ratio'] for r in rows) / len(rows):.3f} |")


if __name__ == "__main__":
    main()
