"""Probe: the pose network's steps as a prior on the geometric steps' lengths (``auto`` only).

Each geometric step's length comes from the depth network's depth at one frame; a frame read wrong
gives one step of the wrong length with its direction and turn right. The pose network's steps
follow the speed from the images alone, at a scale of their own. With variant prior:R:W a step
whose length leaves the pose network's step times their median ratio over the last W steps by more
than R is given that expected length (step_prior.py beside this file). Variants: off (the runtime),
prior:R:W. The runs replace ``GeometricOdometry._emit`` for their duration with one that applies
the prior (the runtime's ``_emit`` otherwise, as it was when the probe ran); nothing of the product
is changed.

Usage: python probe.py DATA_DIR [--variants off,prior:1.3:10] [--sets heldout,...]
(DATA_DIR holds heldout/, heldout-wide/, heldout-close/ in the odometry layout)
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np

import undemon.runtime as ud
from undemon.runtime import geometric

RUNTIME_EMIT = geometric.GeometricOdometry._emit


def _probe_beside(folder: str) -> ModuleType:
    """The probe.py of benchmarks/FOLDER, loaded as a module."""
    spec = importlib.util.spec_from_file_location(f"{folder}.probe", Path(__file__).parents[1] / folder / "probe.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: the essential-matrix probe: its sweep over the held-out drives
ROTATION_PROBE = _probe_beside("geometric-rotation-2026-12-24")
_spec = importlib.util.spec_from_file_location("step_prior", Path(__file__).with_name("step_prior.py"))
STEP_PRIOR = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(STEP_PRIOR)


def emit_with_prior(ratio: float, window: int):
    """``GeometricOdometry._emit`` with every measured step judged by a ``StepLengthPrior`` against the
    pose network's step of the same frames (the fallback "network" only, as auto runs)."""

    def emit(self, keep: int) -> list[np.ndarray]:
        prior = self.__dict__.setdefault("_probe_prior", STEP_PRIOR.StepLengthPrior(ratio, window))
        out = []
        ready, self._steps = self._steps[:len(self._steps) - keep], self._steps[len(self._steps) - keep:]
        for k, future in ready:
            T = future.result()
            if T is None:
                T = self._network_step(k) if self.fallback == "network" else self._previous
            elif self.fallback == "network":
                T, _ = prior.check(T, self._network_step(k))
            self._previous = T
            self._pose = self._pose @ geometric.invert_transform(T)
            out.append(self._pose.copy())
        first_needed = min([k for k, _ in self._steps], default=self.frames_pushed) - self.n
        for index in [i for i in self._prepared if i < first_needed]:
            del self._prepared[index]
        return out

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
