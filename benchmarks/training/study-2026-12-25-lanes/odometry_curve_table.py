"""The table of odometry_curve.sh's outputs: per model folder of OUT, the mean over each set's drives of
t_err (%), snippet ATE (m) and path length ratio, and the mean of the three sets' t_err.

    python odometry_curve_table.py OUT
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

SETS = ("heldout", "heldout-wide", "heldout-close")


def metrics(path: Path) -> dict:
    """The one drive's metrics in an ``undemon-eval pose --json`` file."""
    return next(iter(json.loads(path.read_text())["sequences"].values()))


def main() -> None:
    out = Path(sys.argv[1])
    print("| model | " + " | ".join(f"{s} t_err % / ATE m / path x" for s in SETS) + " | mean t_err % |")
    print("|---" * (len(SETS) + 2) + "|")
    for folder in sorted(p for p in out.iterdir() if (p / "done").is_file()):
        cells, errs = [], []
        for s in SETS:
            rows = [metrics(f) for f in sorted(folder.glob(f"pose_{s}_*.json"))]
            t = sum(r["t_err_pct"] for r in rows) / len(rows)
            a = sum(r["ate_snippet_m"] for r in rows) / len(rows)
            length = sum(r["length_ratio"] for r in rows) / len(rows)
            cells.append(f"{t:.2f} / {a:.4f} / {length:.3f}")
            errs.append(t)
        print(f"| {folder.name} | " + " | ".join(cells) + f" | {sum(errs) / len(errs):.2f} |")


if __name__ == "__main__":
    main()
