"""Probe: each geometric step's translation (its scale) solved with the corners above the horizon
trusted less than those below it.

On real streets the depth network reads the ground and what stands on it near the camera best and
what rises above the horizon (house fronts, tree walls) worst. The geometric step takes its scale from
the corners' depths, nearest first (disparity-weighted), and on a road beside woods most of its
corners are in the foliage. Here the two translation solves of the step (after PnP and after the
rotation's refinement, ``geometric.translation_given_rotation``) weight a corner whose point lies
above the camera's optical axis (camera y < 0, y pointing down) by W more; W = 1 is the runtime as it
was when the probe was written (variant "runtime" in sweep-2026-12-25-0619.txt; since then the runtime
is W = 0, ``GeometricSettings.above_axis_weight``, and variant "runtime" is the package as it is).
Where fewer than ``MIN_BELOW`` corners lie below it, every corner keeps its weight.
The runs replace ``geometric.translation_given_rotation`` for their duration; nothing of the product
is changed.

Usage: python probe.py DATA_DIR [--variants runtime,above:0.3,...] [--sets heldout,...]
(DATA_DIR holds heldout/, heldout-wide/, heldout-close/ in the odometry layout)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import undemon.runtime as ud
from undemon.runtime import geometric

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/, for probe_modules
from probe_modules import probe_beside

MIN_BELOW = 10
RUNTIME_SOLVE = geometric.translation_given_rotation


#: the essential-matrix probe: its sweep over the held-out drives
ROTATION_PROBE = probe_beside("geometric-rotation-2026-12-24")


def above_weighted(weight: float):
    """A ``translation_given_rotation`` whose rows of corners above the optical axis count ``weight`` times
    (the runtime's own ``above_weight``, written from this probe's first version: the same arithmetic),
    whatever the settings pass."""

    def solve(obj: np.ndarray, img: np.ndarray, K: np.ndarray, R: np.ndarray, power: float = 0.0, *_) -> np.ndarray:
        return RUNTIME_SOLVE(obj, img, K, R, power, weight, MIN_BELOW)

    return solve


def run(model: ud.Model, seq: Path, gt: Path, variant: str) -> dict:
    if variant != "runtime":
        geometric.translation_given_rotation = above_weighted(float(variant.split(":")[1]))
    try:
        poses = model.odometry(seq, method="geometric").poses
    finally:
        geometric.translation_given_rotation = RUNTIME_SOLVE
    return ROTATION_PROBE.scored(seq, gt, poses)


def main() -> None:
    ROTATION_PROBE.sweep_main(__doc__.splitlines()[0], "runtime,above:0.3,above:0.1,above:0", run, name_width=12)


if __name__ == "__main__":
    main()
