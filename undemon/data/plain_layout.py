"""A plain folder of rectified stereo video: the training layout for a rig of one's own.

One drive::

    DIR/left/*.png|jpg     left frames, time order = natural sort of the names
    DIR/right/*.png|jpg    right frames, matched to the left ones by that order
    DIR/calib.yaml         the rig (``undemon.formats.stereo_calib``: fx, fy, cx, cy, baseline, fps)

or several, ``DIR/<drive>/left|right/`` with ``DIR/<drive>/calib.yaml`` or one shared
``DIR/calib.yaml``; or one side-by-side video per drive folder (``side_by_side: 1`` in its
``calib.yaml``), split once into ``DIR/.undemon-frames/`` before training. Frames whose
calibration is OpenCV's ``K1, D1, K2, D2, R, T`` alone are rectified once first (``undemon.data.rectify``). Drives
with different rigs train together: each snippet carries its own
camera and baseline. Snippet frames are ``frame_step`` frames apart (a 30 fps rig with step 3
sees KITTI's 10 Hz). Before any training the pairs are checked (``undemon.data.stereo_checks``).
The folder listing is ``undemon.formats.plain``; this module turns it into snippets.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from undemon.errors import BadInputError
from undemon.formats.plain import PlainDrive, is_plain_layout, plain_drives
from undemon.snippet import target_index

if TYPE_CHECKING:
    from undemon.data.snippets import SnippetSource

__all__ = ["PlainDrive", "is_plain_layout", "plain_drives", "plain_snippets", "split_side_by_side", "training_notes"]

#: where a side-by-side video's frames are split to, inside its drive folder (hidden: not a drive)
FRAMES_CACHE = ".undemon-frames"


def plain_snippets(root: Path, snippet: int = 3, frame_step: int = 1, check: bool = True) -> list[SnippetSource]:
    """Training snippets of every drive: n frames ``frame_step`` apart, centred on each frame that
    has them. ``check`` runs :func:`undemon.data.stereo_checks.check_drive` on each drive first."""
    from undemon.data.snippets import SnippetSource
    from undemon.data.stereo_checks import check_counts_and_sizes, check_drive

    if int(frame_step) < 1:
        raise BadInputError(f"--frame-step must be >= 1, got {frame_step}")
    c = target_index(snippet)
    offsets = [(i - c) * int(frame_step) for i in range(snippet)]
    sources = []
    for drive in plain_drives(root):
        if drive.video is not None:
            drive = split_side_by_side(drive)
        if drive.rig.raw_frames:
            from undemon.data.rectify import rectify_drive

            drive = rectify_drive(drive, *check_counts_and_sizes(drive))
        camera = check_drive(drive) if check else drive.rig.camera(*check_counts_and_sizes(drive))
        n = len(drive.left)
        for t in range(n):
            idx = [t + o for o in offsets]
            if idx[0] < 0 or idx[-1] >= n:
                continue
            sources.append(SnippetSource(tuple(drive.left[i] for i in idx), tuple(drive.right[i] for i in idx),
                                         camera, drive.rig.baseline_m))
    return sources


def split_side_by_side(drive: PlainDrive) -> PlainDrive:
    """The drive of a side-by-side video with its frames split once into
    ``DIR/.undemon-frames/<video stem>/left|right/%06d.png`` (kept while the video's size and time
    stamp are the same), as a drive of left/ and right/ frames."""
    import shutil

    import cv2

    from undemon.atomic import atomic_write_text
    from undemon.formats.sequence import list_folder_images

    video = drive.video
    assert video is not None
    cache = drive.folder / FRAMES_CACHE / video.stem
    info = video.stat()
    stamp = f"{video.name} {info.st_size} {info.st_mtime_ns}\n"
    if not ((cache / "source.txt").is_file() and (cache / "source.txt").read_text() == stamp):
        shutil.rmtree(cache, ignore_errors=True)
        (cache / "left").mkdir(parents=True)
        (cache / "right").mkdir()
        cap = cv2.VideoCapture(str(video))
        count = 0
        try:
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                half = frame.shape[1] // 2
                if frame.shape[1] % 2:
                    raise BadInputError(f"{video}: frames {frame.shape[1]} px wide: a side-by-side video's two "
                                        "halves need an even width")
                cv2.imwrite(str(cache / "left" / f"{count:06d}.png"), frame[:, :half])
                cv2.imwrite(str(cache / "right" / f"{count:06d}.png"), frame[:, half:])
                count += 1
        finally:
            cap.release()
        if count == 0:
            raise BadInputError(f"{video}: not a readable video (no frames decoded)")
        atomic_write_text(cache / "source.txt", stamp)
    return PlainDrive(drive.folder, tuple(list_folder_images(cache / "left")),
                      tuple(list_folder_images(cache / "right")), drive.calib_path, drive.rig)


def training_notes(root: Path, frame_step: int = 1) -> list[str]:
    """Lines to print before training on ``root`` (a plain folder's frame-rate note; none for KITTI)."""
    from undemon.data.stereo_checks import frame_rate_note

    if not is_plain_layout(Path(root)):
        return []
    drives = plain_drives(Path(root))
    notes = [f"note: {d.calib_path}: K1, D1, K2, D2, R, T without P1/P2: the frames are rectified first (into "
             f"{d.folder / '.undemon-frames' / 'rectified'}, once)" for d in drives if d.rig.raw_frames]
    note = frame_rate_note(drives, int(frame_step))
    return notes + ([note] if note else [])
