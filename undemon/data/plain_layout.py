"""A plain folder of rectified stereo video: the training layout for a rig of one's own.

One drive::

    DIR/left/*.png|jpg     left frames, time order = natural sort of the names
    DIR/right/*.png|jpg    right frames, matched to the left ones by that order
    DIR/calib.yaml         the rig (``undemon.formats.stereo_calib``: fx, fy, cx, cy, baseline, fps)

or several, ``DIR/<drive>/left|right/`` with ``DIR/<drive>/calib.yaml`` or one shared
``DIR/calib.yaml``. Drives with different rigs train together: each snippet carries its own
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

__all__ = ["PlainDrive", "is_plain_layout", "plain_drives", "plain_snippets", "training_notes"]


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
        camera = check_drive(drive) if check else drive.rig.camera(*check_counts_and_sizes(drive))
        n = len(drive.left)
        for t in range(n):
            idx = [t + o for o in offsets]
            if idx[0] < 0 or idx[-1] >= n:
                continue
            sources.append(SnippetSource(tuple(drive.left[i] for i in idx), tuple(drive.right[i] for i in idx),
                                         camera, drive.rig.baseline_m))
    return sources


def training_notes(root: Path, frame_step: int = 1) -> list[str]:
    """Lines to print before training on ``root`` (a plain folder's frame-rate note; none for KITTI)."""
    from undemon.data.stereo_checks import frame_rate_note

    if not is_plain_layout(Path(root)):
        return []
    note = frame_rate_note(plain_drives(Path(root)), int(frame_step))
    return [note] if note else []
