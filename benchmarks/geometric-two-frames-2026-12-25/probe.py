"""Probe: each geometric step's translation the mean of the one from frame t's depths (the runtime's)
and the one from frame t+1's depths with the same rotation (``geometric.with_both_frames_scale``).

The depth network's error at one frame moves the scale of the step that starts there; the next
frame's depth is independent of that error, and the geometric odometry has it anyway (the depth
network runs on every frame). Variants: runtime (``GeometricSettings()`` as the package has it),
both (the same with ``two_frame_scale=True``), one (``two_frame_scale=False``). The runs replace the
settings ``GeometricOdometry`` starts with for their duration; nothing of the product is changed.

Usage: python probe.py DATA_DIR [--variants one,both] [--sets heldout,...]
(DATA_DIR holds heldout/, heldout-wide/, heldout-close/ in the odometry layout)
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import undemon.runtime as ud
from undemon.runtime import geometric

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/, for probe_modules
from probe_modules import probe_beside

RUNTIME_INIT = geometric.GeometricOdometry.__init__


#: the essential-matrix probe: its sweep over the held-out drives
ROTATION_PROBE = probe_beside("geometric-rotation-2026-12-24")


def run(model: ud.Model, seq: Path, gt: Path, variant: str) -> dict:
    if variant != "runtime":
        def init(self, source, settings=None, **kwargs):
            settings = replace(settings or geometric.GeometricSettings(), two_frame_scale=variant == "both")
            RUNTIME_INIT(self, source, settings, **kwargs)
        geometric.GeometricOdometry.__init__ = init
    try:
        poses = model.odometry(seq, method="geometric").poses
    finally:
        geometric.GeometricOdometry.__init__ = RUNTIME_INIT
    return ROTATION_PROBE.scored(seq, gt, poses)


def main() -> None:
    ROTATION_PROBE.sweep_main(__doc__.splitlines()[0], "one,both", run, name_width=10)


if __name__ == "__main__":
    main()
