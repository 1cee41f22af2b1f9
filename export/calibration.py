"""Calibration frames for int8 quantisation: real images -> network inputs (numpy, OpenCV).

``--calib DIR`` is any folder tree of images (a KITTI sequence, a synthetic ``undemon-synth``
output, a folder of photos). Images are found recursively (hidden files skipped), grouped by
folder and naturally sorted, so consecutive files of one folder are consecutive video frames.
Folders whose name contains "depth" or "disp" are skipped: they hold ground-truth maps
(KITTI ``proj_depth``, ``disp_noc_0``; ``undemon-synth``'s ``depth_2``), not camera frames.
The depth network sees single frames resized to its input; the pose network sees snippets of
``n`` consecutive frames of one folder, stacked target first as in training.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from undemon.errors import BadInputError
from undemon.formats.sequence import IMAGE_SUFFIXES, is_image_file, natural_key
from undemon.model_format import ModelMetadata
from undemon.runtime.image import read_image, to_network_input
from undemon.runtime.motion import stack_pose_input

__all__ = ["CalibrationSet", "find_calibration_images", "calibration_set"]


@dataclass(frozen=True)
class CalibrationSet:
    """Network inputs for one model: ``calib`` feeds the calibrator, ``held_out`` (never seen by
    it) measures int8 vs fp32. Each entry is float32 [1, C, H, W] (C = 3, or 3n for the pose net)."""

    calib: list[np.ndarray]
    held_out: list[np.ndarray]
    source: str

    def describe(self) -> str:
        """One line: counts and where the frames came from."""
        return f"{len(self.calib)} calibration + {len(self.held_out)} held-out inputs from {self.source}"


def find_calibration_images(calib_dir: str | os.PathLike[str]) -> list[list[Path]]:
    """Image files under ``calib_dir`` (recursive, into linked folders too, each real folder once),
    one naturally sorted list per folder.

    Raises:
        BadInputError: ``calib_dir`` is not a folder or holds no images.
    """
    root = Path(calib_dir)
    if not root.is_dir():
        raise BadInputError(f"{root}: --calib must be a folder of images")
    groups: dict[Path, list[Path]] = {}
    seen: set[str] = set()
    for dirpath, dirnames, filenames in os.walk(root, followlinks=True):
        real = os.path.realpath(dirpath)
        if real in seen:  # a folder reached twice through links (or a loop of links): walked once
            dirnames[:] = []
            continue
        seen.add(real)
        dirnames[:] = sorted(d for d in dirnames if not d.startswith(".") and not _ground_truth_folder(d))
        for name in filenames:
            p = Path(dirpath) / name
            if not name.startswith(".") and is_image_file(p):
                groups.setdefault(Path(dirpath), []).append(p)
    if not groups:
        raise BadInputError(f"{root}: no calibration images found ({', '.join(IMAGE_SUFFIXES[:4])}, ... "
                            f"in the folder or below)")
    return [sorted(files, key=natural_key) for _, files in sorted(groups.items(), key=lambda kv: str(kv[0]))]


def _ground_truth_folder(name: str) -> bool:
    lowered = name.lower()
    return "depth" in lowered or "disp" in lowered


def _spread(n_total: int, n_pick: int) -> list[int]:
    """``n_pick`` indices spread evenly over range(n_total) (all of them when n_pick >= n_total)."""
    if n_pick >= n_total:
        return list(range(n_total))
    return sorted({int(round(i)) for i in np.linspace(0, n_total - 1, n_pick)})


def _windows(groups: Sequence[Sequence[Path]], length: int) -> list[list[Path]]:
    """Every run of ``length`` consecutive files inside one folder."""
    return [list(g[i:i + length]) for g in groups for i in range(len(g) - length + 1)]


def _inputs(windows: Sequence[Sequence[Path]], meta: ModelMetadata) -> Iterator[np.ndarray]:
    h, w = meta.input_height, meta.input_width
    for window in windows:
        frames = [to_network_input(read_image(p), h, w)[0] for p in window]
        if meta.kind == "disp":
            yield frames[0][None]
        else:
            yield stack_pose_input(frames, meta.target_index)


def calibration_set(calib_dir: str | os.PathLike[str], meta: ModelMetadata, count: int = 32,
                    held_out: int = 4) -> CalibrationSet:
    """Up to ``count`` calibration inputs and ``held_out`` other inputs for the model ``meta``.

    Inputs are spread evenly over the available frames (depth) or snippets (pose). The held-out
    inputs are frames the calibrator never sees; when every frame is needed for calibration they
    are the horizontally flipped calibration frames instead (different inputs of the same kind).

    Raises:
        BadInputError: no images, too few consecutive frames for a pose snippet, or an unreadable
            image (named).
    """
    if count < 1 or held_out < 0:
        raise ValueError(f"count must be >= 1 and held_out >= 0, got {count}, {held_out}")
    groups = find_calibration_images(calib_dir)
    length = 1 if meta.kind == "disp" else meta.snippet
    windows = _windows(groups, length)
    if not windows:
        raise BadInputError(f"{calib_dir}: the pose model needs {length} consecutive frames in one folder "
                            f"for a calibration snippet; the largest folder has {max(len(g) for g in groups)}")
    if len(windows) >= count + held_out:
        picked = _spread(len(windows), count + held_out)
        step = len(picked) // held_out if held_out else 0
        test_pos = {step // 2 + k * step for k in range(held_out)}
        calib = list(_inputs([windows[i] for j, i in enumerate(picked) if j not in test_pos], meta))
        test = list(_inputs([windows[i] for j, i in enumerate(picked) if j in test_pos], meta))
        source = str(calib_dir)
    else:
        calib = list(_inputs([windows[i] for i in _spread(len(windows), count)], meta))
        test = [np.ascontiguousarray(x[..., ::-1]) for x in calib[:held_out]]
        source = f"{calib_dir} (held-out inputs = flipped calibration frames: too few images for both)"
    return CalibrationSet(calib, test, source)
