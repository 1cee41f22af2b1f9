"""A stereo ROS 2 bag as a plain rig folder, the layout ``undemon-train`` reads (``undemon.formats.plain``).

``bag_rig(bag, left_topic, right_topic, folder)`` writes ``folder/left/%06d.png``,
``folder/right/%06d.png`` (the pairs, in time order), ``folder/calib.yaml`` and ``folder/source.txt``
(what it was made from), so that training runs every check of a plain rig folder on it (counts,
sizes, rectification, the baseline's sign and units, the frame rate) and reads PNG files instead of
decoding the bag at every step:

* the pairs: each left frame with the right frame nearest in header stamp, when each is the
  other's nearest and they are at most ``tolerance_ns`` apart (default: a quarter of the median
  left frame interval; 0: the same stamp); the frames left without a partner are reported, and
  more than ``MAX_UNPAIRED`` of either camera's frames without one is refused;
* the rig: the first ``sensor_msgs/msg/CameraInfo`` beside each image topic; the camera is the left
  projection P (the frames are taken as rectified), the baseline -(P_r[0,3] - P_l[0,3]) / P_r[0,0]
  metres (ROS: P[0,3] = -fx * baseline for the right camera), written as OpenCV's P1 / P2 and read
  back with ``undemon.formats.stereo_calib`` (a vertical rig, a cx that differs, a baseline that
  is not positive or looks like millimetres: one line naming the bag); fps from the median stamp
  interval of the pairs.

Atomic and resumable: the folder is built in a staging folder beside it and renamed into place;
a folder whose ``source.txt`` names the same bag (path, size and time of its files), topics and
tolerance is kept as it is (``--resume`` does not convert again); a conversion that stops leaves no
folder. Each problem is one BadInputError line naming the bag.
"""

from __future__ import annotations

import bisect
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_write_text
from undemon.camera import Camera
from undemon.errors import BadInputError, OutputError
from undemon.formats.stereo_calib import read_stereo_calibration
from undemon.runtime.bag import CAMERA_INFO_TYPE, RosBag, camera_info_beside, first_message
from undemon.runtime.sources import CameraRule
from undemon.wording import counted

__all__ = ["MAX_UNPAIRED", "Pairing", "pair_by_stamp", "bag_rig", "RIG_FOLDER"]

#: the share of a camera's frames that may lack a partner
MAX_UNPAIRED = 0.1
#: the rig folder's name in the run folder
RIG_FOLDER = "bag_rig"
_STAGING = ".bag_rig-staging"


@dataclass(frozen=True)
class Pairing:
    """Left and right frame indices paired by stamp (``pairs``: (left, right) in time order) and the
    frames without a partner; ``tolerance_ns`` the largest stamp difference accepted."""

    pairs: list[tuple[int, int]]
    left_unpaired: list[int]
    right_unpaired: list[int]
    tolerance_ns: int


def _nearest(stamps: Sequence[int], t: int) -> int:
    """Index of the stamp of ``stamps`` (sorted) nearest to ``t`` (the earlier one on a tie)."""
    k = bisect.bisect_left(stamps, t)
    if k == 0:
        return 0
    if k == len(stamps):
        return len(stamps) - 1
    return k if stamps[k] - t < t - stamps[k - 1] else k - 1


def pair_by_stamp(left: Sequence[int], right: Sequence[int], tolerance_ns: int | None = None) -> Pairing:
    """Mutual nearest stamps (ns, each list in time order) at most ``tolerance_ns`` apart (None: a
    quarter of the median left interval, 0 for a single frame)."""
    if tolerance_ns is None:
        tolerance_ns = int(np.median(np.diff(left)) // 4) if len(left) > 1 else 0
    pairs = []
    if right:
        for i, t in enumerate(left):
            j = _nearest(right, t)
            if abs(right[j] - t) <= tolerance_ns and _nearest(left, right[j]) == i:
                pairs.append((i, j))
    paired_l, paired_r = {i for i, _ in pairs}, {j for _, j in pairs}
    return Pairing(pairs, [i for i in range(len(left)) if i not in paired_l],
                   [j for j in range(len(right)) if j not in paired_r], int(tolerance_ns))


def _projection(bag: Path, topic: str, compressed: bool) -> np.ndarray:
    """P [3, 4] of the first CameraInfo beside ``topic`` (BadInputError without one, or with no focal length)."""
    info_topic = camera_info_beside(topic, compressed)
    info = first_message(bag, info_topic, CAMERA_INFO_TYPE)
    if info is None:
        raise BadInputError(f"{bag}: no {CAMERA_INFO_TYPE} on {info_topic} beside {topic}: training needs both "
                            "cameras' projection matrices P (the baseline comes from them)")
    p = np.asarray(info.p, np.float64).reshape(-1)
    if p.size != 12 or not np.isfinite(p).all() or not (p[0] > 0 and p[5] > 0):
        raise BadInputError(f"{bag}: {info_topic}: P holds no focal length (an uncalibrated or unrectified "
                            "camera: training needs rectified frames and their P)")
    return p.reshape(3, 4)


def _calib_text(p_left: np.ndarray, p_right: np.ndarray, size: tuple[int, int], fps: float | None) -> str:
    """calib.yaml in OpenCV's form: P1, P2 (the right one's [0,3] relative to the left's), the size, fps."""
    p2 = p_right.copy()
    p2[0, 3] = p_right[0, 3] - p_left[0, 3] * p_right[0, 0] / p_left[0, 0]

    def matrix(name: str, m: np.ndarray) -> str:
        data = ", ".join(f"{v:.10g}" for v in m.reshape(-1))
        return f"{name}: !!opencv-matrix\n   rows: 3\n   cols: 4\n   dt: d\n   data: [ {data} ]\n"

    text = f"%YAML:1.0\n---\n{matrix('P1', p_left)}{matrix('P2', p2)}image_width: {size[0]}\nimage_height: {size[1]}\n"
    return text + (f"fps: {fps:.6g}\n" if fps else "")


def _source_text(bag: Path, left: str, right: str, tolerance_ns: int | None) -> str:
    """What the folder is made from: the bag's files (size, time), the topics, the tolerance."""
    files = sorted(p for p in ([bag] if bag.is_file() else bag.iterdir()) if p.is_file())
    lines = [f"bag {bag.resolve()}", f"left {left}", f"right {right}", f"tolerance_ns {tolerance_ns}"]
    lines += [f"file {p.name} {p.stat().st_size} {p.stat().st_mtime_ns}" for p in files]
    return "\n".join(lines) + "\n"


def _write_frames(bag: RosBag, indices: Sequence[int], folder: Path) -> tuple[int, int]:
    """The frames ``indices`` (in order) of ``bag`` as ``folder/%06d.png``; their size (width, height)."""
    folder.mkdir(parents=True)
    wanted = {index: k for k, index in enumerate(indices)}
    size = (0, 0)
    rule = CameraRule(None, Camera(1.0, 1.0, 0.5, 0.5, 1, 1, source="none"))
    for frame in bag.frames(rule):
        k = wanted.get(frame.index)
        if k is None:
            continue
        image = frame.read()
        size = (image.shape[1], image.shape[0])
        pixels = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
        if not cv2.imwrite(str(folder / f"{k:06d}.png"), pixels):
            raise OutputError(f"{folder / f'{k:06d}.png'}: cannot write")
    return size


def _checked_pairing(path: Path, left: RosBag, right: RosBag, tolerance_ns: int | None,
                     log: Callable[[str], None]) -> tuple[Pairing, list[int]]:
    """The pairs of the two topics (BadInputError for too many unpaired frames); the left stamps."""
    stamps_l, stamps_r = left.stamps(), right.stamps()
    pairing = pair_by_stamp(stamps_l, stamps_r, tolerance_ns)
    within = f"within {pairing.tolerance_ns / 1e6:g} ms"
    counts = (f"{counted(len(stamps_l), 'frame')} on {left.topic}, {counted(len(stamps_r), 'frame')} on "
              f"{right.topic}: {counted(len(pairing.pairs), 'pair')} by stamp ({within})")
    unpaired = (f"{len(pairing.left_unpaired)} left and {len(pairing.right_unpaired)} right frames without a "
                "partner")
    worst = max(len(pairing.left_unpaired) / max(len(stamps_l), 1), len(pairing.right_unpaired) / max(len(stamps_r), 1))
    if not pairing.pairs or worst > MAX_UNPAIRED:
        fix = ("the topics hold different numbers of frames: record both cameras together"
               if len(stamps_l) != len(stamps_r) else "their stamps lie further apart: give a larger --pair-tolerance")
        raise BadInputError(f"{path}: {counts}, {unpaired} (more than {MAX_UNPAIRED:.0%} of a camera's frames); "
                            f"{fix}")
    if pairing.left_unpaired or pairing.right_unpaired:
        log(f"note: {path}: {counts}; {unpaired} are left out")
    return pairing, stamps_l


def _build(path: Path, left: RosBag, right: RosBag, pairing: Pairing, stamps: list[int], staging: Path) -> None:
    """The rig folder's files in ``staging`` (checked with the plain rig's calibration reader)."""
    size_l = _write_frames(left, [i for i, _ in pairing.pairs], staging / "left")
    size_r = _write_frames(right, [j for _, j in pairing.pairs], staging / "right")
    if size_l != size_r:
        raise BadInputError(f"{path}: left frames {size_l[0]}x{size_l[1]}, right {size_r[0]}x{size_r[1]}: a "
                            "rectified pair has one size")
    paired = [stamps[i] for i, _ in pairing.pairs]
    fps = 1e9 / float(np.median(np.diff(paired))) if len(paired) > 1 and paired[-1] > paired[0] else None
    calib = staging / "calib.yaml"
    p_left = _projection(path, left.topic, left.open().msgtype.endswith("CompressedImage"))
    p_right = _projection(path, right.topic, right.open().msgtype.endswith("CompressedImage"))
    atomic_write_text(calib, _calib_text(p_left, p_right, size_l, fps))
    try:
        read_stereo_calibration(calib)
    except BadInputError as exc:
        problem = str(exc).removeprefix(f"{calib}: ")
        raise BadInputError(f"{path}: the CameraInfo of {left.topic} and {right.topic}: {problem}") from None


def bag_rig(bag: str | os.PathLike[str], left_topic: str, right_topic: str, folder: str | os.PathLike[str], *,
            tolerance_ns: int | None = None, log: Callable[[str], None] = lambda _m: None) -> Path:
    """The plain rig folder ``folder`` of the stereo bag ``bag`` (see the module docstring); kept when
    it is already the same bag's, topics' and tolerance's. Returns ``folder``."""
    path, target = Path(bag), Path(folder)
    if left_topic == right_topic:
        raise BadInputError(f"{path}: --left-topic and --right-topic are both {left_topic}")
    left, right = RosBag(path, left_topic), RosBag(path, right_topic)
    left.open(), right.open()  # the topics: one line listing the image topics when one is not there
    source = _source_text(path, left_topic, right_topic, tolerance_ns)
    if (target / "source.txt").is_file() and (target / "source.txt").read_text() == source:
        log(f"frames of {path}: {target} (converted before)")
        return target
    pairing, stamps = _checked_pairing(path, left, right, tolerance_ns, log)
    staging_root = target.parent / _STAGING
    shutil.rmtree(staging_root, ignore_errors=True)  # a conversion that was killed
    staging_root.mkdir(parents=True, exist_ok=True)
    try:
        staging = Path(tempfile.mkdtemp(dir=staging_root))
        _build(path, left, right, pairing, stamps, staging)
        atomic_write_text(staging / "source.txt", source)
        if target.exists():
            shutil.rmtree(target)
        os.replace(staging, target)
    finally:
        shutil.rmtree(staging_root, ignore_errors=True)
    log(f"frames of {path}: {counted(len(pairing.pairs), 'stereo pair')} in {target}")
    return target
