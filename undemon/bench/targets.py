"""The targets of issue 6, checked against one benchmark run (met / missed, and by how much)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from undemon.bench.runners import Runner
from undemon.bench.stats import LatencyStats

__all__ = ["Target", "evaluate_targets", "FLAT_RSS_MB"]

#: "flat" memory: the RSS grows by less than this from the early to the late part of the run
FLAT_RSS_MB = 10.0


@dataclass(frozen=True)
class Target:
    """One target: ``value`` compared with ``limit`` (``at_most`` or at least)."""

    name: str
    value: float
    limit: float
    unit: str
    at_most: bool

    @property
    def met(self) -> bool | None:
        """True / False, or None when the figure could not be measured."""
        if not math.isfinite(self.value):
            return None
        return self.value <= self.limit if self.at_most else self.value >= self.limit

    def line(self) -> str:
        """``[met] name: value (limit)`` with the miss in absolute and relative terms."""
        if self.met is None:
            return f"[n/a]    {self.name}: not measured"
        sign = "<=" if self.at_most else ">="
        text = f"{self.name}: {self.value:.3g} {self.unit} (target {sign} {self.limit:g} {self.unit})"
        if self.met:
            return f"[met]    {text}"
        miss = abs(self.value - self.limit)
        return f"[missed] {text}, by {miss:.3g} {self.unit} ({100 * miss / self.limit:.0f}%)"


def evaluate_targets(stats: Mapping[str, LatencyStats], runners: Sequence[Runner], e2e: Mapping[str, float],
                     import_s: float) -> list[Target]:
    """The issue's targets from the measured figures (missing figures give ``met`` None)."""
    def p50(key: str) -> float:
        s = stats.get(key)
        return s.p50_ms if s is not None else float("nan")

    have = {f"{r.model}/{r.runtime}" for r in runners}
    int8 = p50("disp/ort-int8")
    pose = p50("pose/ort-int8") if "pose/ort-int8" in have else p50("pose/ort-fp32")
    nan = float("nan")
    return [
        Target("depth net ORT int8 p50", int8, 35.0, "ms", True),
        Target("ORT int8 speed-up over PyTorch eager", p50("disp/torch-eager") / int8, 5.0, "x", False),
        Target("ORT int8 speed-up over OpenCV dnn", p50("disp/opencv-dnn") / int8, 3.0, "x", False),
        Target("pose net p50 (the file the runtime uses)", pose, 5.0, "ms", True),
        Target("end-to-end depth / network rate", 100 * e2e.get("depth_ips", nan) / e2e.get("model_ips", nan), 80.0,
               "%", False),
        Target("odometry (pose only)", e2e.get("odometry_fps", nan), 50.0, "frames/s", False),
        Target("import undemon.runtime", import_s, 0.5, "s", True),
        Target("peak RSS of undemon-infer depth", e2e.get("peak_rss_mb", nan), 400.0, "MB", True),
        Target("RSS growth of undemon-infer depth during the run", e2e.get("rss_growth_mb", nan), FLAT_RSS_MB, "MB", True),
    ]
