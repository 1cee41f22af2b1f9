"""The resolution study's table from its scored folders (eval/*, track/*), as markdown on stdout.

    python study_table.py [STUDY_FOLDER]

Columns: the nine real frames (mean over frames and pooled Abs Rel, d1; fp32), the stereo pair in
colour and grey (every pixel under 80 m), the held-out drives at 256x512 (Abs Rel, d1), the
far-field offset on the held-out drives (median predicted - true disparity, pixels at 512 wide,
for true disparities of 2-3, 4-6 and 6-10 px) and the grey drive's snippet ATE and path length
with the runtime's default odometry.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path


def _json(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}


def _offsets(path: Path) -> list[str]:
    """Median disparity offsets (px) of the 2-3, 4-6 and 6-10 px bins of a bias_probe output."""
    text = path.read_text(encoding="utf-8") if path.is_file() else ""
    found = dict(re.findall(r"^\s+(\d+\.\d)-\s*[\d.]+ px .*?median ([+-][\d.]+) px", text, re.M))
    return [found.get(low, "-") for low in ("2.0", "4.0", "6.0")]


def row(name: str, folder: Path) -> str:
    """One markdown row of a scored folder."""
    real = _json(folder / "real" / "figures.json")
    obj = real.get("object", {}).get("model", {})
    stereo = real.get("stereo", {})
    drive = real.get("drive", {}).get("metrics", {}).get("model", {})
    cells = [name]
    cells += [f"{obj['mean']['abs_rel']:.3f}", f"{obj['pooled']['abs_rel']:.3f}", f"{obj['mean']['d1']:.3f}"] \
        if obj else ["-"] * 3
    for view in ("colour", "grey"):
        m = stereo.get(view, {}).get("model", {}).get("none", {}).get("metrics")
        cells.append(f"{m['abs_rel']:.3f}" if m else "-")
    for s in ("heldout", "heldout-wide"):
        d = _json(folder / f"depth_{s}.json")
        cells += [f"{d['abs_rel']:.4f}", f"{d['d1']:.3f}"] if d else ["-", "-"]
    cells += _offsets(folder / "bias_heldout.txt")
    ate, path = drive.get("ate_snippet_m"), drive.get("length_ratio")
    cells += [f"{ate:.3f}" if ate is not None else "-", f"{path:.3f}" if path is not None else "-"]
    return "| " + " | ".join(cells) + " |"


def main(study: Path) -> None:
    head = ["model", "real Abs Rel", "real pooled", "real d1", "stereo colour", "stereo grey", "heldout Abs Rel",
            "heldout d1", "wide Abs Rel", "wide d1", "offset 2-3 px", "offset 4-6 px", "offset 6-10 px",
            "drive ATE m", "drive path x"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for folder in sorted((study / "eval").glob("*")) + sorted((study / "track").glob("*")):
        if (folder / "done").is_file():
            print(row(f"{folder.parent.name}/{folder.name}", folder))


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
