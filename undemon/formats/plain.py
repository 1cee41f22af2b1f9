"""A plain folder of rectified stereo video, the layout of a rig of one's own (torch-free)::

    DIR/left/*.png|jpg     left frames, time order = natural sort of the names
    DIR/right/*.png|jpg    right frames, matched to the left ones by that order
    DIR/calib.yaml         the rig (``undemon.formats.stereo_calib``: fx, fy, cx, cy, baseline, fps)

or several drives, ``DIR/<drive>/left|right/`` with ``DIR/<drive>/calib.yaml`` or one shared
``DIR/calib.yaml``; or, in place of ``left/`` and ``right/``, one side-by-side stereo video with
``side_by_side: 1`` in its ``calib.yaml`` (left image in the left half). Training reads it through
``undemon.data.plain_layout``; ``undemon-infer
odometry DIR`` reads ``DIR/left`` (``undemon.formats.sequence.frame_folder``) with the camera of
``DIR/calib.yaml`` (``undemon.formats.find_calibration``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from undemon.errors import BadInputError
from undemon.formats.sequence import is_image_file, is_video_file, list_folder_images, natural_key
from undemon.formats.stereo_calib import (
    CALIB_NAMES,
    StereoCalibration,
    find_stereo_calibration,
    read_stereo_calibration,
)

__all__ = ["PlainDrive", "is_plain_layout", "plain_drives", "side_by_side_video"]


@dataclass(frozen=True)
class PlainDrive:
    """One drive of a plain folder: its left and right frames (time order) and its rig."""

    folder: Path
    left: tuple[Path, ...]
    right: tuple[Path, ...]
    calib_path: Path
    rig: StereoCalibration
    video: Path | None = None  # a side-by-side stereo video instead of left/ and right/ (frames empty)

    @property
    def name(self) -> str:
        return self.folder.name


def side_by_side_video(folder: Path) -> Path | None:
    """The one video of ``folder`` when its ``calib.yaml`` says ``side_by_side: 1`` (and there is no
    ``left/``), else None; BadInputError when such a folder holds no video or several."""
    if (folder / "left").is_dir():
        return None
    calib = find_stereo_calibration(folder)
    if calib is None or not read_stereo_calibration(calib).side_by_side:
        return None
    videos = sorted((p for p in folder.iterdir() if p.is_file() and is_video_file(p) and not p.name.startswith(".")),
                    key=natural_key)
    if len(videos) != 1:
        raise BadInputError(f"{calib}: side_by_side: 1, but {folder} holds {len(videos)} videos: put one "
                            "side-by-side video per drive folder")
    return videos[0]


def _is_drive(folder: Path) -> bool:
    return (folder / "left").is_dir() or side_by_side_video(folder) is not None


def _drive_folders(root: Path) -> list[Path]:
    if _is_drive(root):
        return [root]
    return sorted((d for d in root.iterdir() if d.is_dir() and not d.name.startswith(".") and _is_drive(d)),
                  key=natural_key)


def is_plain_layout(root: Path) -> bool:
    """Whether ``root`` holds ``left/`` or drives ``<drive>/left/`` (or side-by-side videos)."""
    root = Path(root)
    return root.is_dir() and bool(_drive_folders(root))


def plain_drives(root: Path) -> list[PlainDrive]:
    """The drives of a plain folder, each with its frames and rig.

    Raises BadInputError (one line, naming the folder and the fix) when there is no ``left/``, a
    ``right/`` is missing or empty, or a drive has no calibration.
    """
    root = Path(root)
    if not root.is_dir():
        raise BadInputError(f"{root}: data folder not found")
    folders = _drive_folders(root)
    if not folders:
        raise BadInputError(f"{root}: no left/ folder (a plain stereo folder holds left/ and right/, or "
                            "<drive>/left/ and <drive>/right/, with calib.yaml)")
    drives = []
    for folder in folders:
        video = side_by_side_video(folder)
        if video is not None:
            calib = find_stereo_calibration(folder)
            drives.append(PlainDrive(folder, (), (), calib, read_stereo_calibration(calib), video))
            continue
        left = [p for p in list_folder_images(folder / "left") if is_image_file(p)]
        if not left:
            raise BadInputError(f"{folder / 'left'}: no frames (PNG or JPEG images)")
        if not (folder / "right").is_dir():
            raise BadInputError(f"{folder}: no right/ folder beside left/ (the right camera's frames, same names "
                                "or the same natural order)")
        right = list_folder_images(folder / "right")
        calib = find_stereo_calibration(folder) or (find_stereo_calibration(root) if folder != root else None)
        if calib is None:
            raise BadInputError(f"{folder}: no {CALIB_NAMES[0]} (fx, cx, cy in pixels, baseline in metres, fps; or "
                                "OpenCV's stereo calibration) in this folder" + ("" if folder == root else
                                                                                 f" or in {root}"))
        drives.append(PlainDrive(folder, tuple(left), tuple(right), calib, read_stereo_calibration(calib)))
    return drives
