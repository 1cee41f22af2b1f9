"""Probe: the pose network's steps as a prior on the geometric steps' lengths (``auto`` only).

Each geometric step's length comes from the depth network's depth at one frame; a frame read wrong
gives one step of the wrong length with its direction and turn right. The pose network's steps
follow the speed from the images alone, at a scale of their own. With variant prior:R:W a step
whose length leaves the pose network's step times their median ratio over the last W steps by more
than R is given that expected length (step_prior.py beside this file). Variants: off (the runtime),
prior:R:W. The runs replace ``GeometricOdometry._emit`` for their duration with one that applies
the prior before the runtime's ``_emit`` chains the steps; nothing of the product is changed.

Usage: python probe.py DATA_DIR [--variants off,prior:1.3:10] [--sets heldout,...]
(DATA_DIR holds heldout/, heldout-wide/, heldout-close/ in the odometry layout)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import undemon.runtime as ud
from undemon.runtime import geometric

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/, for probe_modules
from probe_modules import load_module, probe_beside

RUNTIME_EMIT = geometric.GeometricOdometry._emit


#: the essential-matrix probe: its sweep over the held-out drives
ROTATION_PROBE = probe_beside("geometric-rotation-2026-12-24")
STEP_PRIOR = load_module(Path(__file__).with_name("step_prior.py"), "step_prior")


def emit_with_prior(ratio: float, window: int):
    """``GeometricOdometry._emit`` with every measured step about to be emitted judged first by a
    ``StepLengthPrior`` against the pose network's step of the same frames (the fallback "network"
    only, as auto runs); the runtime's ``_emit`` then chains them."""

    def emit(self, keep: int) -> list[np.ndarray]:
        prior = self.__dict__.setdefault("_probe_prior", STEP_PRIOR.StepLengthPrior(ratio, window))
        if self.fallback == "network":
            for i, (k, future) in enumerate(self._steps[:len(self._steps) - keep]):
                T = future.result()
                if T is not None:
                    self._steps[i] = (k, geometric._done(prior.check(T, self._network_step(k))[0]))
        return RUNTIME_EMIT(self, keep)

    return emit


def run(model: ud.Model, seq: Path, gt: Path, variant: str) -> dict:
    if variant != "off":
        _, ratio, window = variant.split(":")
        geometric.GeometricOdometry._emit = emit_with_prior(float(ratio), int(window))
    try:
        poses = model.odometry(seq, method="auto").poses
    finally:
        geometric.GeometricOdometry._emit = RUNTIME_EMIT
    return ROTATION_PROBE.scored(seq, gt, poses)


def main() -> None:
    ROTATION_PROBE.sweep_main(__doc__.splitlines()[0], "off,prior:1.3:10", run, name_width=13)


if __name__ == "__main__":
    main()
