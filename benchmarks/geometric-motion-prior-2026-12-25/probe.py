"""Probe: the previous step's motion as a second hypothesis of each geometric step.

Each step is solved as the runtime solves it (``geometric.solve_step``), and a second time from the
previous step's motion: the corners it reprojects within the RANSAC threshold at their depth taken as
RANSAC's inliers and that motion as its answer, so that the runtime's own LM refinement, scale solve and
rotation refinement follow (first written as ``solve_step`` with PnP's RANSAC replaced; since the choice,
the runtime's ``_StepSolve.better_of`` at the variant's margin, the same arithmetic). The two final steps' inliers are counted on
the same corners (the lifted corners reprojected within the threshold at their depth); the
previous-motion step is kept where its count exceeds ``M`` times the runtime step's (variant
``prior:M``; "runtime" is the package as it is: since the choice, the package's own second start,
``GeometricSettings.motion_prior_margin`` = 0.9, written from this probe, which the variants leave
out to run their own). No prior for a drive's first step, or after a step
the geometry could not measure. The runs replace ``geometric.solve_step`` for their duration;
nothing of the product is changed.

Usage: python probe.py DATA_DIR [--variants runtime,prior:1.0,...] [--sets heldout,...]
(DATA_DIR holds heldout/, heldout-wide/, heldout-close/ in the odometry layout)
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

import undemon.runtime as ud
from undemon.runtime import geometric

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/, for probe_modules
from probe_modules import probe_beside

RUNTIME_SOLVE = geometric.solve_step

#: the essential-matrix probe: its sweep over the held-out drives
ROTATION_PROBE = probe_beside("geometric-rotation-2026-12-24")


class MotionPrior:
    """A ``solve_step`` that also tries the previous step's motion at margin ``margin``; ``kept``: how often
    that won. Since the choice it is the runtime's own second start (``geometric._StepSolve.better_of``, written
    from this probe's first version: the same arithmetic) at the variant's margin, counted."""

    def __init__(self, margin: float) -> None:
        self.margin, self.previous, self.kept, self.steps = margin, None, 0, 0

    def __call__(self, p0, p1, z, K, settings, ransac_px, baseline_m, width_px=None, prior=None):
        step = RUNTIME_SOLVE(p0, p1, z, K, settings, ransac_px, baseline_m, width_px)  # without the runtime's own second start
        prior, self.previous = self.previous, None
        if step.T is None:
            return step
        self.steps += 1
        if prior is not None:
            settings = dataclasses.replace(settings, motion_prior_margin=self.margin)
            ok, obj = geometric._lifted(p0, z, K, settings, baseline_m)
            solver = geometric._StepSolve(p0, p1, z, K, settings, ransac_px, baseline_m, width_px, ok, obj,
                                          p1[ok].astype(np.float64))
            chosen = solver.better_of(step, prior)
            step, self.kept = chosen, self.kept + (chosen is not step)
        self.previous = step.T
        return step


def run(model: ud.Model, seq: Path, gt: Path, variant: str) -> dict:
    solve = MotionPrior(float(variant.split(":")[1])) if variant != "runtime" else None
    if solve is not None:
        geometric.solve_step = solve
    try:
        poses = model.odometry(seq, method="geometric").poses
    finally:
        geometric.solve_step = RUNTIME_SOLVE
    scores = ROTATION_PROBE.scored(seq, gt, poses)
    if solve is not None:
        print(f"# {seq.name} {variant}: the previous motion kept in {solve.kept} of {solve.steps} steps", flush=True)
    return scores


def main() -> None:
    ROTATION_PROBE.sweep_main(__doc__.splitlines()[0], "runtime,prior:1.0,prior:0.95,prior:0.9", run, name_width=12)


if __name__ == "__main__":
    main()
