"""The end-to-end jobs of ``undemon-infer`` as a child process of the benchmark (no CLI involved).

``python -m undemon.bench.infer_child depth|odometry INPUT OUT MODEL THREADS`` runs
``undemon.runtime``'s depth job (default ``--save`` outputs) or odometry job with the model's
``auto`` backend and precision and the inference threads ``undemon-infer`` would use on a machine
of THREADS cores, and prints the backend line.
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["main"]


def main(argv: list[str]) -> int:
    """Run one job; returns the exit status (0)."""
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator

    task, source, out, model, threads = argv[0], Path(argv[1]), Path(argv[2]), Path(argv[3]), int(argv[4])
    out.mkdir(parents=True, exist_ok=True)
    if task == "depth":
        from undemon.runtime.depth_job import run_depth_job
        from undemon.runtime.inputs import expand_inputs

        bundle = ModelBundle.load(model, need=("disp",), threads=threads)
        print(bundle.describe(), file=sys.stderr)
        run_depth_job(expand_inputs([str(source)]), out, DepthEstimator(bundle))
    elif task == "odometry":
        from undemon.runtime.inputs import open_sequence
        from undemon.runtime.motion import PoseNetSource
        from undemon.runtime.odometry_job import pose_only_threads, run_odometry_job

        # as undemon-infer odometry picks on a machine of `threads` cores
        bundle = ModelBundle.load(model, need=("pose",), threads=pose_only_threads(threads))
        print(bundle.describe(), file=sys.stderr)
        run_odometry_job(open_sequence(source), out, PoseNetSource(bundle))
    else:
        raise SystemExit(f"unknown task {task!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
