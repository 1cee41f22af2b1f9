"""Latency statistics and the interleaved (round-robin) timing loop (numpy only).

Every runner is timed in the same loop: iteration i runs runner 1, 2, ..., k once each, so
that load changes on a shared machine hit all runners alike; compare them as ratios.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["LatencyStats", "summarize", "time_interleaved"]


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


def time_interleaved(runners: Mapping[str, Callable[[], object]], runs: int, warmup: int = 3,
                     on_iteration: Callable[[int], None] = lambda _i: None) -> dict[str, LatencyStats]:
    """Call each runner ``warmup`` times (untimed), then ``runs`` rounds of one timed call each,
    in a fixed round-robin order; returns the stats per runner name."""
    if runs < 1 or warmup < 0:
        raise ValueError(f"runs must be >= 1 and warmup >= 0, got {runs}, {warmup}")
    for _ in range(warmup):
        for fn in runners.values():
            fn()
    times: dict[str, list[float]] = {name: [] for name in runners}
    for i in range(runs):
        for name, fn in runners.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
        on_iteration(i)
    return {name: summarize(t) for name, t in times.items()}
