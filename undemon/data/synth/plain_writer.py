"""Write synthetic drives as a plain stereo folder (``undemon-synth --layout plain``): the layout
a rig of one's own produces (``undemon.data.plain_layout``), with the generator's ground truth.

One drive (``sequences=1``)::

    OUT/left/%06d.png, OUT/right/%06d.png    rectified RGB frames, 10 Hz
    OUT/calib.yaml                           fx, fy, cx, cy (pixels), baseline (metres), fps
    OUT/depth/%06d.png                       left depth, uint16 = m x 256, 0 = none (for evaluation)
    OUT/poses.txt, OUT/times.txt             left-camera poses (KITTI lines), timestamps (seconds)

Several: the same under ``OUT/NN/`` per drive (NN = %02d). The frames are the generator's KITTI
odometry output (same seed, same pixels), rendered into ``OUT/.undemon-synth-odometry/`` and moved
into place when every drive is done (``undemon.data.synth.writer.generate`` renders them;
``into_plain_layout`` moves them). An interrupted render leaves that folder, for ``resume`` (a
finished plain folder has none, so ``resume`` renders it again).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from undemon.atomic import atomic_write_text
from undemon.formats.calib import camera_from_odometry_calib
from undemon.formats.image import image_size
from undemon.formats.stereo_calib import calib_yaml_text

__all__ = ["into_plain_layout"]

_MOVED = {"image_2": "left", "image_3": "right", "depth_2": "depth"}


def into_plain_layout(staging: Path, out: Path, sequences: int) -> int:
    """Move the drives rendered in the odometry layout into ``staging`` into the plain layout in
    ``out`` (see the module docstring), write each drive's ``calib.yaml`` and ``out/synth.json``;
    ``staging`` is removed, however this ends. Returns the number of files in ``out``."""
    try:
        for k in range(sequences):
            seq = staging / "sequences" / f"{k:02d}"
            drive = out if sequences == 1 else out / f"{k:02d}"
            drive.mkdir(parents=True, exist_ok=True)
            for src, dst in _MOVED.items():
                if (drive / dst).exists():
                    shutil.rmtree(drive / dst)
                os.replace(seq / src, drive / dst)
            os.replace(seq / "times.txt", drive / "times.txt")
            os.replace(staging / "poses" / f"{k:02d}.txt", drive / "poses.txt")
            first = sorted((drive / "left").iterdir())[0]
            w, h = image_size(first)
            cam, baseline = camera_from_odometry_calib(seq / "calib.txt", w, h)
            atomic_write_text(drive / "calib.yaml", calib_yaml_text(cam.fx, cam.fy, cam.cx, cam.cy, baseline, 10.0))
        info = json.loads((staging / "synth.json").read_text())
        info.update({"layout": "plain", "drives": [f"{k:02d}" for k in range(sequences)] if sequences > 1 else ["."]})
        info.pop("splits", None)
        atomic_write_text(out / "synth.json", json.dumps(info, indent=2) + "\n")
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return sum(1 for _ in out.rglob("*") if _.is_file())
