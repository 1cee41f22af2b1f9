"""Find stereo snippets in a KITTI raw root or a KITTI odometry root (torch-free).

KITTI raw: ``DATE/DATE_drive_NNNN_sync/image_02|image_03/data/%010d.png`` with
``DATE/calib_cam_to_cam.txt``; frames chosen by an Eigen-style split list, or every frame of every
drive that is not an Eigen test scene. KITTI odometry: ``sequences/NN/image_2|image_3/%06d.png``
with ``sequences/NN/calib.txt``. The synthetic generator writes both layouts. A plain stereo
folder (``DIR/left``, ``DIR/right``, ``calib.yaml``) goes to ``undemon.data.plain_layout``.
Snippet frames are ``frame_step`` frames apart (1: consecutive).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from undemon.camera import Camera
from undemon.data.snippets import SnippetSource
from undemon.errors import BadInputError
from undemon.formats.image import image_size
from undemon.snippet import target_index

__all__ = ["detect_layout", "raw_snippets", "odometry_snippets", "find_snippets", "default_split",
           "ODOMETRY_TEST_SEQUENCES"]

IMAGE_EXTS = (".png", ".jpg")
ODOMETRY_TEST_SEQUENCES = ("09", "10")  # the standard odometry test sequences (SfMLearner / monodepth2)


def detect_layout(root: Path) -> str:
    """'raw' or 'odometry'; BadInputError when ``root`` is neither (raw wins when both exist)."""
    root = Path(root)
    if not root.is_dir():
        raise BadInputError(f"{root}: data folder not found")
    if any(root.glob("*/calib_cam_to_cam.txt")):
        return "raw"
    if (root / "sequences").is_dir() and any((root / "sequences").glob("*/image_2")):
        return "odometry"
    raise BadInputError(f"{root}: not a KITTI layout (expected DATE/calib_cam_to_cam.txt of KITTI raw, "
                        f"or sequences/NN/image_2 of KITTI odometry) nor a plain stereo folder (left/, right/, "
                        f"calib.yaml)")


def _image(folder: Path, stem: str) -> Path | None:
    for ext in IMAGE_EXTS:
        p = folder / f"{stem}{ext}"
        if p.is_file():
            return p
    return None


def _camera_from_projections(P2: np.ndarray, P3: np.ndarray, width: int, height: int,
                             source: str) -> tuple[Camera, float]:
    from undemon.formats import stereo_from_projections

    fx, fy, cx, cy, baseline = stereo_from_projections(P2, P3)
    if not baseline > 0:
        raise BadInputError(f"{source}: stereo baseline {baseline:.4f} m is not positive (P2/P3 swapped?)")
    return Camera(fx, fy, cx, cy, width, height, source=source), float(baseline)


def _snippet_offsets(snippet: int, frame_step: int = 1) -> list[int]:
    c = target_index(snippet)
    return [i * int(frame_step) for i in range(-c, snippet - c)]


def default_split(root: Path, which: str) -> Path | None:
    """``root/splits/{which}_files.txt`` when present (the generator writes them), else None."""
    p = Path(root) / "splits" / f"{which}_files.txt"
    return p if p.is_file() else None


def raw_snippets(root: Path, snippet: int = 3, split: Path | None = None,
                 exclude_scenes: set[str] | None = None, frame_step: int = 1) -> list[SnippetSource]:
    """Snippets of a KITTI raw root, centred on the split's frames (or every frame of every drive).

    Frames whose neighbours are missing are skipped; a split entry's side is ignored (both images
    of the stereo pair are used). ``exclude_scenes`` holds drive names (``DATE_drive_NNNN``).
    """
    from undemon.formats import read_cam_to_cam, read_split

    root = Path(root)
    if split is not None:
        entries = [(e.folder, e.frame) for e in read_split(split)]
        centres = list(dict.fromkeys(entries))  # dedupe l/r duplicates, keep order
    else:
        centres = []
        for drive in sorted(root.glob("*/*_sync")):
            name = drive.name.removesuffix("_sync")
            if exclude_scenes and name in exclude_scenes:
                continue
            for img in sorted((drive / "image_02" / "data").glob("*.*")):
                if img.suffix in IMAGE_EXTS and img.stem.isdigit():
                    centres.append((f"{drive.parent.name}/{drive.name}", int(img.stem)))
    cameras: dict[str, tuple[Camera, float]] = {}
    sources = []
    for folder, frame in centres:
        drive = root / folder
        left, right = [], []
        for off in _snippet_offsets(snippet, frame_step):
            stem = f"{frame + off:010d}"
            lp, rp = _image(drive / "image_02" / "data", stem), _image(drive / "image_03" / "data", stem)
            if lp is None or rp is None:
                break
            left.append(lp)
            right.append(rp)
        else:
            date = folder.split("/")[0]
            if date not in cameras:
                calib_path = root / date / "calib_cam_to_cam.txt"
                calib = read_cam_to_cam(calib_path)
                w, h = image_size(left[0])
                cameras[date] = _camera_from_projections(calib["P_rect_02"], calib["P_rect_03"], w, h,
                                                         str(calib_path))
            camera, baseline = cameras[date]
            stem = f"{frame:010d}"
            gt = drive / "proj_depth" / "groundtruth" / "image_02" / f"{stem}.png"
            velo = drive / "velodyne_points" / "data" / f"{stem}.bin"
            sources.append(SnippetSource(tuple(left), tuple(right), camera, baseline,
                                         gt if gt.is_file() else None, velo if velo.is_file() else None))
    return sources


def odometry_snippets(root: Path, snippet: int = 3, sequences: list[str] | None = None,
                      frame_step: int = 1) -> list[SnippetSource]:
    """Snippets over KITTI odometry sequences (default: all but the test sequences 09 and 10)."""
    from undemon.formats import read_odometry_calib

    root = Path(root)
    seq_dirs = sorted(p for p in (root / "sequences").iterdir() if p.is_dir() and re.fullmatch(r"\d+", p.name))
    if sequences is not None:
        seq_dirs = [p for p in seq_dirs if p.name in set(sequences)]
    elif len(seq_dirs) > len(ODOMETRY_TEST_SEQUENCES):
        seq_dirs = [p for p in seq_dirs if p.name not in ODOMETRY_TEST_SEQUENCES]
    sources = []
    for seq in seq_dirs:
        frames = sorted((int(p.stem), p) for p in (seq / "image_2").glob("*.*") if p.stem.isdigit())
        if not frames:
            continue
        calib = read_odometry_calib(seq / "calib.txt")
        w, h = image_size(frames[0][1])
        camera, baseline = _camera_from_projections(calib["P2"], calib["P3"], w, h, str(seq / "calib.txt"))
        by_index = dict(frames)
        for idx, _ in frames:
            left, right = [], []
            for off in _snippet_offsets(snippet, frame_step):
                lp = by_index.get(idx + off)
                rp = _image(seq / "image_3", f"{idx + off:06d}")
                if lp is None or rp is None:
                    break
                left.append(lp)
                right.append(rp)
            else:
                gt = seq / "depth_2" / f"{idx:06d}.png"
                sources.append(SnippetSource(tuple(left), tuple(right), camera, baseline, gt if gt.is_file() else None))
    return sources


def find_snippets(root: Path, snippet: int = 3, which: str = "train", frame_step: int = 1) -> list[SnippetSource]:
    """The ``which`` ("train" or "val") snippets of a KITTI raw or odometry root or a plain stereo folder.

    Raw: ``root/splits/{which}_files.txt`` when present; else, for "train", every drive that is not
    an Eigen test scene, and for "val", none. Odometry: training sequences; no validation. Plain:
    every drive, checked first (``undemon.data.stereo_checks``); no validation.
    """
    from undemon.data.plain_layout import is_plain_layout, plain_snippets
    from undemon.formats import packaged_split

    root = Path(root)
    if int(frame_step) < 1:
        raise BadInputError(f"--frame-step must be >= 1, got {frame_step}")
    if is_plain_layout(root):
        return plain_snippets(root, snippet, frame_step) if which == "train" else []
    layout = detect_layout(root)
    if layout == "raw":
        split = default_split(root, which)
        if split is not None:
            return raw_snippets(root, snippet, split, frame_step=frame_step)
        if which != "train":
            return []
        test_scenes = set(Path(packaged_split("test_scenes_eigen.txt")).read_text().split())
        return raw_snippets(root, snippet, None, exclude_scenes=test_scenes, frame_step=frame_step)
    return odometry_snippets(root, snippet, frame_step=frame_step) if which == "train" else []
