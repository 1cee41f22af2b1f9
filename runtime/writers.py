"""Per-image depth outputs, chosen with ``save`` (``undemon-infer depth --save``); all written atomically.

* ``npy``: ``STEM_depth.npy``, float32 (H, W) metres, NaN where invalid (exact; the cheapest).
* ``depth16``: ``STEM_depth.png``, uint16 (H, W) metres x 256 (KITTI), 0 where invalid.
* ``color``: ``STEM_disp.jpg``, colour (magma) disparity for viewing, scaled per image to its 99th
  percentile, invalid black (JPEG quality 90: a picture to look at, a tenth of a PNG's CPU time).
* ``ply``: ``STEM.ply``, coloured point cloud in camera coordinates (metres).

``DEFAULT_SAVE`` = npy + color: the metric depth and a picture of it.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_save_npy, atomic_write_bytes
from undemon.errors import BadInputError, OutputError
from undemon.formats.depth_png import write_depth_png
from undemon.formats.prediction_source import INFER_DEPTH_SUFFIX  # the name undemon-eval depth --pred reads
from undemon.runtime.depth import DepthResult
from undemon.runtime.pointcloud import depth_to_points, write_ply

__all__ = ["check_output_dir", "output_names", "colorize_disparity", "write_png", "write_jpeg", "write_depth_npy",
           "write_depth16", "write_color", "write_point_cloud", "write_depth_outputs", "SAVE_KINDS", "DEFAULT_SAVE",
           "parse_save", "SUFFIXES"]

#: output kinds, in the order they are written
SAVE_KINDS = ("npy", "depth16", "color", "ply")
DEFAULT_SAVE = ("npy", "color")
#: file name suffix of each kind (after the stem)
SUFFIXES = {"npy": INFER_DEPTH_SUFFIX, "depth16": "_depth.png", "color": "_disp.jpg", "ply": ".ply"}
JPEG_QUALITY = 90
#: pixels sampled for the colour scale's percentile (a strided subset of a bigger map; the 99th
#: percentile of 16k samples is within a fraction of a colour level of the whole map's)
_PERCENTILE_SAMPLES = 16384
#: maps with more pixels are coloured at a stride (see ``colorize_disparity``): 256 x 512
_COLOUR_PIXELS = 256 * 512


def parse_save(text: str | Sequence[str] | None, ply: bool = False) -> tuple[str, ...]:
    """``"npy,depth16"`` (or a sequence of names; None: ``DEFAULT_SAVE``) -> kinds in ``SAVE_KINDS``
    order, plus "ply" when ``ply``. Raises BadInputError for an unknown or empty list."""
    if text is None:
        names = list(DEFAULT_SAVE)
    else:
        parts = text.split(",") if isinstance(text, str) else list(text)
        names = [n.strip().lower() for n in parts if n.strip()]
        unknown = [n for n in names if n not in SAVE_KINDS]
        if unknown or not names:
            raise BadInputError(f"--save: unknown output {', '.join(unknown) or '(none given)'}; choose from "
                                f"{', '.join(SAVE_KINDS)} (comma-separated)")
    if ply:
        names.append("ply")
    return tuple(k for k in SAVE_KINDS if k in names)


def check_output_dir(out_dir: Path) -> None:
    """Prove before any work that ``out_dir`` can be written, without creating it (its files'
    atomic writes create it, so a run that fails before its first output leaves no empty
    folder); OutputError (exit 3) otherwise. A folder that does not exist yet is proved
    through its nearest existing parent."""
    blocker = next((p for p in (out_dir, *out_dir.parents) if p.exists() and not p.is_dir()), None)
    if blocker is not None:
        raise OutputError(f"{out_dir}: output folder cannot be written: {blocker} is a file, not a folder")
    existing = next((p for p in (out_dir, *out_dir.parents) if p.is_dir()), Path("."))
    try:
        fd, probe = tempfile.mkstemp(prefix=".undemon-write-test-", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{out_dir}: output folder cannot be written ({exc.strerror or exc})") from None


def output_names(stem: str, save: Sequence[str] = DEFAULT_SAVE) -> list[str]:
    """File names written for an image with stem ``stem`` (``save``: kinds of ``SAVE_KINDS``)."""
    return [f"{stem}{SUFFIXES[k]}" for k in SAVE_KINDS if k in save]


def colorize_disparity(disparity: np.ndarray) -> np.ndarray:
    """BGR uint8 (H, W, 3) magma rendering of a disparity map (H, W); NaN and inf -> black.

    Colours run from the map's minimum to its 99th percentile (from at most
    ``_PERCENTILE_SAMPLES`` pixels). Maps over ``_COLOUR_PIXELS`` are coloured on a strided copy
    (at least the networks' own resolution) and resized back (bilinear): the same picture for a
    few times less CPU.
    """
    h, w = disparity.shape[:2]
    step = int(np.ceil(np.sqrt(disparity.size / _COLOUR_PIXELS))) if disparity.size > _COLOUR_PIXELS else 1
    small = np.ascontiguousarray(disparity[::step, ::step], dtype=np.float32)
    finite = np.isfinite(small)
    all_finite = bool(finite.all())
    values = small.reshape(-1) if all_finite else small[finite]
    if values.size:
        hi = float(np.percentile(values[::-(-values.size // _PERCENTILE_SAMPLES)], 99))
        lo = float(values.min())
    else:
        lo, hi = 0.0, 1.0
    scale = 255.0 / (hi - lo) if hi > lo else 0.0
    if not all_finite:
        small = np.where(finite, small, np.float32(lo))
    # (x - lo) * scale, rounded and saturated to 0..255 (x >= lo, so the absolute value is a no-op)
    norm = cv2.convertScaleAbs(small, alpha=scale, beta=-lo * scale)
    colour = cv2.applyColorMap(norm, cv2.COLORMAP_MAGMA)
    if step > 1:
        colour = cv2.resize(colour, (w, h), interpolation=cv2.INTER_LINEAR)
    if not (all_finite and np.isfinite(disparity.min()) and np.isfinite(disparity.max())):  # NaN propagates
        colour[~np.isfinite(disparity)] = 0
    return colour


def write_png(path: Path, image: np.ndarray) -> None:
    """Encode ``image`` (BGR or gray) as PNG and write it atomically."""
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise OutputError(f"{path}: PNG encoding failed")
    atomic_write_bytes(path, buf.tobytes())


def write_jpeg(path: Path, image: np.ndarray, quality: int = JPEG_QUALITY) -> None:
    """Encode ``image`` (BGR or gray uint8) as JPEG and write it atomically."""
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise OutputError(f"{path}: JPEG encoding failed")
    atomic_write_bytes(path, buf.tobytes())


def write_depth_npy(path: Path, result: DepthResult) -> None:
    """``npy``: the depth map, float32 (H, W) metres, NaN where invalid, written atomically."""
    atomic_save_npy(path, np.asarray(result.depth_m, dtype=np.float32))


def write_depth16(path: Path, result: DepthResult) -> None:
    """``depth16``: the depth map as a KITTI 16-bit PNG (metres x 256, 0 where invalid), atomically."""
    write_depth_png(path, result.depth_m)


def write_color(path: Path, result: DepthResult) -> None:
    """``color``: the disparity in colour (``colorize_disparity``) as JPEG, atomically."""
    write_jpeg(path, colorize_disparity(result.disparity_px))


def write_point_cloud(path: Path, result: DepthResult, rgb: np.ndarray | None = None, stride: int = 1) -> None:
    """``ply``: coloured point cloud (camera coordinates, metres) of every ``stride``-th row and
    column; colours from ``rgb`` (RGB uint8 (H, W, 3)) when given. Written atomically."""
    xyz, colours = depth_to_points(result.depth_m, result.camera, rgb, stride=stride)
    write_ply(path, xyz, colours)


def write_depth_outputs(out_dir: Path, stem: str, result: DepthResult, rgb: np.ndarray | None = None,
                        save: Sequence[str] = DEFAULT_SAVE, ply_stride: int = 1) -> list[Path]:
    """Write the ``save`` outputs of one image (kinds of ``SAVE_KINDS``); returns their paths.

    Args:
        rgb: the input as RGB uint8 (H, W, 3), for the point-cloud colours ("ply").
        ply_stride: keep every n-th row and column in the point cloud.
    """
    paths = []
    for kind in SAVE_KINDS:
        if kind not in save:
            continue
        path = out_dir / f"{stem}{SUFFIXES[kind]}"
        if kind == "ply":
            write_point_cloud(path, result, rgb, ply_stride)
        else:
            {"npy": write_depth_npy, "depth16": write_depth16, "color": write_color}[kind](path, result)
        paths.append(path)
    return paths
