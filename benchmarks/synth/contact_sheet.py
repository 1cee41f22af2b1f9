"""Contact sheets of synthetic presets: a PNG grid of left images (and depth) per preset.

    python benchmarks/synth/contact_sheet.py --preset city --out benchmarks/synth/sheet_city.png

Rows are drives 0..D-1 (seed 0), columns frames; each image is followed by its depth
(turbo colour map of 1/depth, black = sky or farther than 255 m).
"""

from __future__ import annotations

import argparse

import cv2
import numpy as np

from undemon.data.synth import make_sequence
from undemon.data.synth.presets import drive_type


def _depth_image(depth: np.ndarray) -> np.ndarray:
    inv = np.where(np.isfinite(depth) & (depth < 255), 1.0 / np.maximum(depth, 1e-3), 0.0)
    grey = np.clip(inv / 0.5 * 255, 0, 255).astype(np.uint8)  # 2 m and closer: full scale
    out = cv2.applyColorMap(grey, cv2.COLORMAP_TURBO)
    out[inv == 0] = 0
    return out


def sheet(preset: str, drives: int, frames: tuple[int, ...], height: int, width: int, seed: int) -> np.ndarray:
    """[rows, cols, 3] BGR grid: a row a drive, (image, depth) pairs of the given frames."""
    rows = []
    for k in range(drives):
        seq = make_sequence(seed, k, max(frames) + 1, height, width, preset=preset)
        cells = []
        for i in frames:
            f = seq.render(i)
            img = cv2.cvtColor(f.left, cv2.COLOR_RGB2BGR)
            cv2.putText(img, f"{drive_type(seed, k, preset)} {k} f{i}", (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                        (255, 255, 255), 1, cv2.LINE_AA)
            cells += [img, _depth_image(f.depth)]
        rows.append(np.concatenate(cells, axis=1))
    return np.concatenate(rows, axis=0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--drives", type=int, default=3)
    ap.add_argument("--frames", type=int, nargs="+", default=[0, 30])
    ap.add_argument("--height", type=int, default=128)
    ap.add_argument("--width", type=int, default=384)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    grid = sheet(a.preset, a.drives, tuple(a.frames), a.height, a.width, a.seed)
    cv2.imwrite(a.out, grid, [cv2.IMWRITE_PNG_COMPRESSION, 9])


if __name__ == "__main__":
    main()
