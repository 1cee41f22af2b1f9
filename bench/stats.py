"""Latency statistics and the interleaved block timing loop (numpy only).

``time_blocks``: in each round every runner runs one block of ``block`` consecutive timed calls
(after untimed calls for at least ``warm_ms`` of wall time, at least one), runner after runner,
the order rotating from round to round, so that load changes on a shared machine hit all
runners alike (compare them as ratios). Before each block the loop sleeps ``settle`` seconds, longer than any thread
pool here spin-waits after its
last call (onnxruntime's intra-op pool, OpenMP's 200 ms block time): every runner starts its
block from idle threads and none spins into another's block. The CPU time this process burns
during the second half of each pause is recorded per runner (``spin_ms``): about 0 when the
pause was long enough.

Why a warm-up of some milliseconds rather than one call: after the pause the first calls of a
short network are slow while the cores wake up (the paper-size PoseNet on OpenVINO after a 0.3 s
sleep, per call position: ``benchmarks/runtime-2026-12-15/warmup_positions.txt``); the pause is
there to keep one runtime's spinning threads out of another's block, not to time a waking machine.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["LatencyStats", "summarize", "time_blocks", "BlockTiming"]


@dataclass(frozen=True)
class LatencyStats:
    """Wall-clock latency of one runner over ``runs`` timed calls (milliseconds)."""

    p50_ms: float
    p90_ms: float
    min_ms: float
    mean_ms: float
    runs: int

    def as_dict(self) -> dict[str, float | int]:
        """JSON-ready fields."""
        return {"p50_ms": self.p50_ms, "p90_ms": self.p90_ms, "min_ms": self.min_ms, "mean_ms": self.mean_ms,
                "runs": self.runs}


def summarize(times_s: list[float]) -> LatencyStats:
    """Stats of call durations in seconds; ValueError on an empty list."""
    if not times_s:
        raise ValueError("no timings")
    ms = np.asarray(times_s, np.float64) * 1000.0
    return LatencyStats(float(np.percentile(ms, 50)), float(np.percentile(ms, 90)), float(ms.min()),
                        float(ms.mean()), int(ms.size))


@dataclass(frozen=True)
class BlockTiming:
    """``time_blocks``' result: stats per runner, CPU ms burnt late in the pause after its blocks."""

    stats: dict[str, LatencyStats]
    spin_ms: dict[str, float]
    block: int
    settle_s: float
    warm_ms: float = 0.0


def time_blocks(runners: Mapping[str, Callable[[], object]], runs: int, block: int = 5, settle: float = 0.3,
                warmup: int = 1, warm_ms: float = 20.0) -> BlockTiming:
    """``warmup`` untimed calls per runner, then rounds of one block per runner (see the module
    docstring; each block after untimed calls for ``warm_ms``, at least one) until each has
    ``runs`` timed calls; returns stats and the spin check."""
    if runs < 1 or block < 1 or warmup < 0 or settle < 0:
        raise ValueError(f"runs and block must be >= 1, warmup and settle >= 0; got {runs}, {block}, {warmup}, "
                         f"{settle}")
    names = list(runners)
    for name in names:
        for _ in range(warmup):
            runners[name]()
    times: dict[str, list[float]] = {name: [] for name in names}
    spin: dict[str, list[float]] = {name: [] for name in names}
    previous: str | None = None
    rounds = 0
    while any(len(t) < runs for t in times.values()):
        order = names[rounds % len(names):] + names[:rounds % len(names)]
        rounds += 1
        for name in order:
            if len(times[name]) >= runs:
                continue
            time.sleep(settle / 2)
            cpu0 = time.process_time()
            time.sleep(settle / 2)
            if previous is not None:
                spin[previous].append(1000.0 * (time.process_time() - cpu0))
            fn = runners[name]
            warm_until = time.perf_counter() + warm_ms / 1000.0
            fn()  # untimed: caches, pages and the cores' wake-up after the pause
            while time.perf_counter() < warm_until:
                fn()
            for _ in range(min(block, runs - len(times[name]))):
                t0 = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - t0)
            previous = name
    time.sleep(settle / 2)
    cpu0 = time.process_time()
    time.sleep(settle / 2)
    if previous is not None:
        spin[previous].append(1000.0 * (time.process_time() - cpu0))
    return BlockTiming({n: summarize(t) for n, t in times.items()},
                       {n: float(np.mean(v)) if v else 0.0 for n, v in spin.items()}, block, settle, warm_ms)
