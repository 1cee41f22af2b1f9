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

import argparse
import importlib.util
from dataclasses import replace
from pathlib import Path
from types import ModuleType

import undemon.runtime as ud
from undemon.eval.pose_eval import PoseSequence, evaluate_poses
from undemon.formats import read_kitti_poses
from undemon.runtime import geometric

RUNTIME_INIT = geometric.GeometricOdometry.__init__


def _probe_beside(folder: str) -> ModuleType:
    """The probe.py of benchmarks/FOLDER, loaded as a module."""
    spec = importlib.util.spec_from_file_location(f"{folder}.probe", Path(__file__).parents[1] / folder / "probe.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: the essential-matrix probe: its sweep over the held-out drives
ROTATION_PROBE = _probe_beside("geometric-rotation-2026-12-24")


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
    G = read_kitti_poses(gt)
    return evaluate_poses([PoseSequence(seq.name, G, poses)], snippet=3).per_sequence[seq.name]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("--variants", default="one,both")
    ap.add_argument("--sets", default="heldout,heldout-wide,heldout-close")
    args = ap.parse_args()
    model = ud.Model.load()
    print(f"model: {model.describe()}", flush=True)
    ROTATION_PROBE.sweep(model, args.data, args.sets, args.variants, run, name_width=10)


if __name__ == "__main__":
    main()
