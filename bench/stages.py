"""CPU time per image of each stage of ``undemon-infer depth``, and the rate 2 cores allow.

Each stage runs alone, in this process, on the same frames as the end-to-end run, with OpenCV on
one thread (as in the pipeline, ``undemon.runtime.pipeline.IO_OPENCV_THREADS``):

* ``decode`` (``read_image``), ``resize`` (``network_input``: resize to the network, to float),
  ``depth`` (network output -> depth at the image's size), and each output of ``--save``
  (encode + atomic write into a scratch folder): thread CPU time (``time.thread_time``);
* ``network``: process CPU time (all of the backend's threads, spin-waiting included) per run, the
  runs back to back as in the pipeline.

A pipeline on ``cores`` cores cannot exceed ``cores / (sum of the stages' CPU time per image)``
images per second: the bound that the end-to-end rate is compared with.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from undemon.runtime.depth import DepthEstimator
from undemon.runtime.image import NO_FAST_PNG_ENV, fast_png_decoder, read_image
from undemon.runtime.pipeline import IO_OPENCV_THREADS, opencv_threads
from undemon.runtime.writers import DEFAULT_SAVE, write_depth_outputs

__all__ = ["StageCosts", "stage_costs", "decoder_costs"]


@dataclass
class StageCosts:
    """Mean CPU milliseconds per image of each stage (``ms``), in pipeline order."""

    ms: dict[str, float] = field(default_factory=dict)
    cores: int = 2

    @property
    def outside_network_ms(self) -> float:
        """Every stage but the network: decode, resize, depth, the writes."""
        return sum(v for k, v in self.ms.items() if k != "network")

    @property
    def total_ms(self) -> float:
        return sum(self.ms.values())

    @property
    def bound_per_s(self) -> float:
        """``cores`` / total CPU time per image: the most images/s the pipeline can reach."""
        return 1000.0 * self.cores / self.total_ms if self.total_ms > 0 else float("inf")

    def line(self) -> str:
        parts = ", ".join(f"{k} {v:.1f}" for k, v in self.ms.items())
        return (f"CPU ms per image: {parts}; outside the network {self.outside_network_ms:.1f}, total "
                f"{self.total_ms:.1f}: {self.cores} cores allow at most {self.bound_per_s:.1f} images/s")


def _thread_ms(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    result = fn()  # untimed: first-call costs
    t0 = time.thread_time()
    for _ in range(repeat):
        result = fn()
    return 1000.0 * (time.thread_time() - t0) / repeat, result


def stage_costs(estimator: DepthEstimator, frames: Sequence[Path], cores: int, repeat: int = 5,
                save: Sequence[str] = DEFAULT_SAVE) -> StageCosts:
    """Mean CPU time per image of every stage over ``frames`` (each stage ``repeat`` times per frame)."""
    costs: dict[str, list[float]] = {}

    def add(name: str, ms: float) -> None:
        costs.setdefault(name, []).append(ms)

    with opencv_threads(IO_OPENCV_THREADS), tempfile.TemporaryDirectory(prefix="undemon-stages-") as tmp:
        out = Path(tmp)
        for path in frames:
            ms, image = _thread_ms(lambda p=path: read_image(p), repeat)
            add("decode", ms)
            ms, x = _thread_ms(lambda im=image: estimator.network_input(im), repeat)
            add("resize", ms)
            disp = estimator.run_network(x)
            cpu0 = time.process_time()
            for _ in range(repeat):
                disp = estimator.run_network(x)
            add("network", 1000.0 * (time.process_time() - cpu0) / repeat)
            h, w = image.shape[:2]
            ms, result = _thread_ms(lambda d=disp, w=w, h=h: estimator.result(d, w, h), repeat)
            add("depth", ms)
            for kind in save:
                ms, _ = _thread_ms(lambda k=kind, r=result: write_depth_outputs(out, "x", r, None, (k,)), repeat)
                add(f"write {kind}", ms)
    return StageCosts({k: float(np.mean(v)) for k, v in costs.items()}, cores)


def decoder_costs(frames: Sequence[Path], rounds: int = 3) -> dict[str, float]:
    """Mean thread CPU ms of ``read_image`` per frame with the fast PNG decoder (when installed) and
    with OpenCV's, in alternating rounds; keys are the decoders' names."""
    names = ([fast_png_decoder()] if fast_png_decoder() else []) + ["OpenCV"]
    ms: dict[str, list[float]] = {n: [] for n in names}
    before = os.environ.get(NO_FAST_PNG_ENV)
    try:
        with opencv_threads(IO_OPENCV_THREADS):
            for _ in range(rounds):
                for name in names:
                    os.environ[NO_FAST_PNG_ENV] = "1" if name == "OpenCV" else "0"
                    for path in frames:
                        ms[name].append(_thread_ms(lambda p=path: read_image(p), 1)[0])
    finally:
        if before is None:
            os.environ.pop(NO_FAST_PNG_ENV, None)
        else:
            os.environ[NO_FAST_PNG_ENV] = before
    return {n: float(np.mean(v)) for n, v in ms.items()}
