"""The nine real frames' figures of one ``benchmarks/real_streets.py`` run in one picture, 3 x 3.

    python benchmarks/real_streets_montage.py RUN_FOLDER OUT.png|OUT.jpg [--scale 0.5]

Each tile is the run's ``frame_NNNNNN.png`` (image | LiDAR | prediction | error, top to bottom),
resized by ``--scale`` under a label with the frame's id and its Abs Rel from the run's figures.json.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_path


def _abs_rel(figures: dict, frame: str) -> float:
    """The frame's metric Abs Rel in a real_streets figures.json."""
    return float(figures["object"]["model"]["per_frame"][frame]["metric"]["abs_rel"])


def tile(path: Path, scale: float, label: str) -> np.ndarray:
    """One frame's figure resized by ``scale``, with ``label`` written in its top left corner."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise SystemExit(f"error: {path}: not a readable image")
    image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    band = np.zeros((22, image.shape[1], 3), np.uint8)  # the label above the figure, on black
    cv2.putText(band, label, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return np.vstack([band, image])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--scale", type=float, default=0.5)
    args = parser.parse_args(argv)
    frames = sorted(args.run.glob("frame_*.png"))
    if len(frames) != 9:
        raise SystemExit(f"error: {args.run}: {len(frames)} frame figures, expected 9")
    figures = json.loads((args.run / "figures.json").read_text(encoding="utf-8"))
    tiles = []
    for path in frames:
        frame = path.stem.split("_", 1)[1]
        tiles.append(tile(path, args.scale, f"{frame}  Abs Rel {_abs_rel(figures, frame):.3f}"))
    h, w = max(t.shape[0] for t in tiles), max(t.shape[1] for t in tiles)
    tiles = [cv2.copyMakeBorder(t, 0, h - t.shape[0], 0, w - t.shape[1], cv2.BORDER_CONSTANT) for t in tiles]
    grid = np.vstack([np.hstack(tiles[r * 3:r * 3 + 3]) for r in range(3)])
    with atomic_path(args.out) as tmp:  # the temporary name keeps the .png suffix
        if not cv2.imwrite(str(tmp), grid):
            raise SystemExit(f"error: {args.out}: cannot be written")
    print(f"wrote {args.out}: {grid.shape[1]}x{grid.shape[0]}")


if __name__ == "__main__":
    main()
