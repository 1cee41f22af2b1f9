"""Table of benchmarks/test_time_averaging.sh's raw outputs (OUT/*.json) -> stdout and OUT/table.md.

    python benchmarks/test_time_table.py benchmarks/test-time-DATE-TIME
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

SETS = ("heldout", "heldout-wide", "heldout-close")
VARIANTS = {"plain": "one way (default)", "both": "--both-directions", "mirror": "--mirror-average",
            "mirror_both": "--mirror-average --both-directions"}


def _load(path: Path) -> dict:
    return json.loads(path.read_text())


def depth_rows(out: Path) -> list[str]:
    rows = ["| depth | precision | one run: Abs Rel / d1 | --mirror-average: Abs Rel / d1 |", "|---|---|---|---|"]
    for s in SETS:
        for precision in ("runtime", "fp32"):
            cells = []
            for mirror in ("plain", "mirror"):
                d = _load(out / f"depth_{s}_{precision}_{mirror}.json")
                cells.append(f"{d['abs_rel']:.4f} / {d['d1']:.4f}")
            name = "int8 (the runtime's default)" if precision == "runtime" else "fp32"
            rows.append(f"| {s} | {name} | {cells[0]} | {cells[1]} |")
    for precision in ("runtime", "fp32"):
        cells = []
        for mirror in ("plain", "mirror"):
            r = _load(out / f"real_{precision}_{mirror}.json")
            cells.append(f"{r['metrics']['abs_rel']:.3f} / {r['metrics']['d1']:.3f} (above / below the horizon "
                         f"{r['above_horizon']['abs_rel']:.3f} / {r['below_horizon']['abs_rel']:.3f})")
        name = "int8 (the runtime's default)" if precision == "runtime" else "fp32"
        rows.append(f"| real KITTI frame | {name} | {cells[0]} | {cells[1]} |")
    return rows


def pose_rows(out: Path) -> list[str]:
    rows = ["| pose | averaging | t_err % (mean; per drive) | ATE snip m | RPE t m | RPE r deg | step r | length x |",
            "|---|---|---|---|---|---|---|---|"]
    for s in SETS:
        for variant, label in VARIANTS.items():
            name = re.compile(rf"pose_{re.escape(s)}_\d+_{variant}\.json")
            seqs = sorted(p for p in out.glob(f"pose_{s}_*.json") if name.fullmatch(p.name))
            per = [next(iter(_load(p)["sequences"].values())) for p in seqs]
            mean = lambda k, per=per: sum(m[k] for m in per) / len(per)  # noqa: E731
            drives = ", ".join(f"{m['t_err_pct']:.1f}" for m in per)
            rows.append(f"| {s} ({len(per)}) | {label} | {mean('t_err_pct'):.2f} ({drives}) | {mean('ate_snippet_m'):.4f} | "
                        f"{mean('rpe_trans_rmse_m'):.4f} | {mean('rpe_rot_rmse_deg'):.4f} | {mean('step_corr'):.3f} | "
                        f"{mean('length_ratio'):.3f} |")
    for variant, label in VARIANTS.items():
        m = next(iter(_load(out / f"pose_samples_sequence_{variant}.json")["sequences"].values()))
        rows.append(f"| samples/sequence | {label} | - | {m['ate_snippet_m']:.4f} | {m['rpe_trans_rmse_m']:.4f} | "
                    f"{m['rpe_rot_rmse_deg']:.4f} | {m['step_corr']:.3f} | {m['length_ratio']:.3f} |")
    return rows


def main() -> None:
    out = Path(sys.argv[1])
    machine = (out / "machine.txt").read_text().split("\n")
    text = "\n".join([f"Test-time averaging, {out.name} ({'; '.join(x.strip() for x in machine if x)})", "",
                      *depth_rows(out), "", *pose_rows(out), ""])
    print(text)
    (out / "table.md").write_text(text)


if __name__ == "__main__":
    main()
