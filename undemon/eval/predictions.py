"""Where the depth evaluation's predictions come from (torch-free): saved files, or a model.

A predictor is ``predict(i, sample) -> (depth [H, W] metres, disparity [H, W] pixels)`` at the
ground truth's size, for split line ``i``; pixels without a prediction are NaN in both
(``undemon.disparity``). Sources:

* a folder written by ``undemon-infer depth --out DIR``: ``DIR/STEM_depth.npy`` per split image
  (STEM = the image's file name without extension; depth in metres, NaN invalid), each checked
  against the record of the image it was predicted from (``undemon.formats.prediction_source``);
* one ``.npy`` [N, H, W] (or [H, W] for one image): disparity as a fraction of width, or depth in
  metres when the file name ends in ``_depth.npy`` (as ``undemon-infer`` names them) or
  ``kind="depth"``;
* one ``.npz`` with an array ``disp`` (fraction of width) or ``depth`` (metres);
* a disparity function (a model): ``model_predictor``.

Disparities are resized (bilinear) to the ground truth and converted with that frame's camera
(f_x, baseline); depths are resized and converted back to disparity for D1-all with the frame's
f_x and the baseline of the model that predicted them (``disparity_baseline_m``; default: the
frame's), so that D1-all judges the network's own disparity, as it does for a model run here.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from undemon.disparity import disparity_px_from_depth
from undemon.errors import BadInputError
from undemon.eval.depth_data import DepthSample, disparity_to_depth, load_predictions
from undemon.formats.prediction_source import INFER_DEPTH_SUFFIX, check_source, missing_records_note, read_source

__all__ = ["Predictor", "INFER_DEPTH_SUFFIX", "file_predictor", "folder_predictor", "model_predictor",
           "predictor_for"]

Predictor = Callable[[int, DepthSample], tuple[np.ndarray, np.ndarray]]

#: the per-image depth file ``undemon-infer depth`` writes: STEM + this suffix


def _depth_at(depth: np.ndarray, s: DepthSample, baseline_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(depth m, disparity px) at the sample's size from a depth map in metres at any size; the
    disparity with the frame's f_x and ``baseline_m`` (None: the frame's baseline)."""
    d = np.asarray(depth, dtype=np.float32)
    if d.shape != (s.height, s.width):
        d = cv2.resize(d, (s.width, s.height), interpolation=cv2.INTER_LINEAR)
    return d, disparity_px_from_depth(d, s.fx, s.baseline if baseline_m is None else baseline_m)


def file_predictor(pred_path: Path, count: int, kind: str = "auto", *,
                   disparity_baseline_m: float | None = None) -> Predictor:
    """Predictor from one ``.npy`` / ``.npz`` holding a map per split line (see the module docstring).

    kind: "auto" (by file: ``.npz`` key, ``*_depth.npy`` = depth, other ``.npy`` = disparity),
    "disp" or "depth".
    """
    maps, found = load_predictions(pred_path)
    if kind == "auto":
        kind = "depth" if Path(pred_path).name.endswith(INFER_DEPTH_SUFFIX) else found
    if maps.shape[0] != count:
        raise BadInputError(f"{pred_path}: {maps.shape[0]} predictions, but the split has {count} images")

    def predict(i: int, s: DepthSample) -> tuple[np.ndarray, np.ndarray]:
        m = np.asarray(maps[i], dtype=np.float32)
        return disparity_to_depth(m, s) if kind == "disp" else _depth_at(m, s, disparity_baseline_m)

    return predict


def folder_predictor(folder: Path, stems: Sequence[str], *, disparity_baseline_m: float | None = None,
                     log: Callable[[str], None] = lambda _m: None) -> Predictor:
    """Predictor from ``undemon-infer depth``'s output folder: ``folder/STEM_depth.npy`` per split image.

    Raises BadInputError before any work when two split images share a STEM (one folder cannot
    hold both) or a file is missing, and for a prediction whose record names another image than
    the split's (``check_source``); ``log`` gets one note when some have no record (older outputs).
    """
    folder = Path(folder)
    twice = [s for s, n in Counter(stems).items() if n > 1]
    if twice:
        raise BadInputError(f"{folder}: the split has {len(twice)} image names twice (e.g. {twice[0]} in two "
                            f"folders), so one folder of STEM{INFER_DEPTH_SUFFIX} files cannot tell them apart: "
                            "stack the maps into one .npy / .npz (a 'depth' array, split order)")
    files = [folder / f"{s}{INFER_DEPTH_SUFFIX}" for s in stems]
    missing = [f for f in files if not f.is_file()]
    if missing:
        raise BadInputError(f"{missing[0]}: prediction not found ({len(missing)} of {len(files)} split images "
                            f"have no {INFER_DEPTH_SUFFIX} file in {folder}; run undemon-infer depth on the "
                            "split's images with --out there)")
    note = missing_records_note(folder, stems)
    if note is not None:
        log(note)

    def predict(i: int, s: DepthSample) -> tuple[np.ndarray, np.ndarray]:
        record = read_source(folder, stems[i])
        if record is not None:
            check_source(files[i], record, s.image)
        maps, _ = load_predictions(files[i])
        if maps.shape[0] != 1:
            raise BadInputError(f"{files[i]}: expected one [H, W] depth map, got shape {maps.shape}")
        return _depth_at(maps[0], s, disparity_baseline_m)

    return predict


def model_predictor(disparity_of: Callable[[Path], np.ndarray], baseline_m: float) -> Predictor:
    """Predictor running a disparity model: ``disparity_of(image_path)`` -> [h, w] fraction of width.

    The disparity is resized to the ground truth and converted with the frame's f_x and
    ``baseline_m`` (the model's training baseline, or the user's).
    """

    def predict(i: int, s: DepthSample) -> tuple[np.ndarray, np.ndarray]:
        return disparity_to_depth(disparity_of(s.image), replace(s, baseline=baseline_m))

    return predict


def predictor_for(pred_path: Path, stems: Sequence[str], kind: str = "auto", *,
                  disparity_baseline_m: float | None = None, log: Callable[[str], None] = lambda _m: None
                  ) -> Predictor:
    """``folder_predictor`` for a folder, else ``file_predictor`` (``stems``: the split's image names,
    ``undemon.eval.depth_data.split_image_stems``; ``disparity_baseline_m``: depths -> disparities;
    ``log``: the folder's note)."""
    if Path(pred_path).is_dir():
        if kind == "disp":
            raise BadInputError(f"{pred_path}: a folder of predictions holds depths ({INFER_DEPTH_SUFFIX}), "
                                "not disparities")
        return folder_predictor(pred_path, stems, disparity_baseline_m=disparity_baseline_m, log=log)
    return file_predictor(pred_path, len(stems), kind, disparity_baseline_m=disparity_baseline_m)
