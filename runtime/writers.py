"""Per-image depth outputs: ``STEM_depth.npy``, ``STEM_depth.png``, ``STEM_disp.png``, ``STEM.ply``.

* ``STEM_depth.npy``: float32 (H, W) metres, NaN where invalid.
* ``STEM_depth.png``: uint16 (H, W) metres x 256 (KITTI), 0 where invalid.
* ``STEM_disp.png``: colour (magma) disparity, scaled per image to its 99th percentile; invalid black.
* ``STEM.ply`` (optional): coloured point cloud in camera coordinates (metres).
All written atomically.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_path, atomic_save_npy, atomic_write_bytes
from undemon.errors import OutputError
from undemon.formats.depth_png import write_depth_png
from undemon.runtime.depth import DepthResult
from undemon.runtime.pointcloud import depth_to_points, write_ply

__all__ = ["check_output_dir", "output_names", "colorize_disparity", "write_png", "write_depth_outputs"]


def check_output_dir(out_dir: Path) -> None:
    """Create ``out_dir`` and prove it writable before any work; OutputError (exit 3) otherwise."""
    probe = out_dir / ".undemon-write-test"
    blocker = next((p for p in (out_dir, *out_dir.parents) if p.exists() and not p.is_dir()), None)
    if blocker is not None:
        raise OutputError(f"{out_dir}: output folder cannot be written: {blocker} is a file, not a folder")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        with atomic_path(probe) as tmp:
            tmp.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise OutputError(f"{out_dir}: output folder cannot be written ({exc.strerror or exc})") from None


def output_names(stem: str, ply: bool = False) -> list[str]:
    """File names written for an image with stem ``stem``."""
    names = [f"{stem}_depth.npy", f"{stem}_depth.png", f"{stem}_disp.png"]
    return names + [f"{stem}.ply"] if ply else names


def colorize_disparity(disparity: np.ndarray) -> np.ndarray:
    """BGR uint8 (H, W, 3) magma rendering of a disparity map; NaN -> black."""
    valid = np.isfinite(disparity)
    if np.any(valid):
        hi = float(np.percentile(disparity[valid], 99))
        lo = float(np.min(disparity[valid]))
    else:
        lo, hi = 0.0, 1.0
    scale = 255.0 / (hi - lo) if hi > lo else 0.0
    norm = np.clip((np.where(valid, disparity, lo) - lo) * scale, 0, 255).astype(np.uint8)
    colour = cv2.applyColorMap(norm, cv2.COLORMAP_MAGMA)
    colour[~valid] = 0
    return colour


def write_png(path: Path, image: np.ndarray) -> None:
    """Encode ``image`` (BGR or gray) as PNG and write it atomically."""
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise OutputError(f"{path}: PNG encoding failed")
    atomic_write_bytes(path, buf.tobytes())


def write_depth_outputs(out_dir: Path, stem: str, result: DepthResult, rgb: np.ndarray | None = None,
                        ply: bool = False, ply_stride: int = 1) -> list[Path]:
    """Write the outputs of one image; returns their paths.

    Args:
        rgb: the input as RGB uint8 (H, W, 3), for the point-cloud colours.
        ply_stride: keep every n-th row and column in the point cloud.
    """
    names = output_names(stem, ply)
    paths = [out_dir / n for n in names]
    atomic_save_npy(paths[0], result.depth_m.astype(np.float32))
    write_depth_png(paths[1], result.depth_m)
    write_png(paths[2], colorize_disparity(result.disparity_px))
    if ply:
        xyz, colours = depth_to_points(result.depth_m, result.camera, rgb, stride=ply_stride)
        write_ply(paths[3], xyz, colours)
    return paths
