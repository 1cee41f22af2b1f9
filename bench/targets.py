"""The package's own performance targets, checked against one benchmark run (met / missed, and by how much)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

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


def evaluate_targets(stats: Mapping[str, LatencyStats], chosen: Mapping[str, str], e2e: Mapping[str, float],
                     import_s: float, flags: Sequence[str] = (), disp_size: tuple[int, int] | None = None
                     ) -> list[Target]:
    """The package's performance targets from the measured figures (missing figures give ``met`` None).

    ``chosen``: the runtime ``undemon-infer`` loads per network (``"disp" -> "openvino-int8"``);
    ``flags``: the CPU's; the 25 ms target applies to the paper size (256x512) on AMX only.
    """
    def p50(key: str) -> float:
        s = stats.get(key)
        return s.p50_ms if s is not None else float("nan")

    nan = float("nan")
    disp_rows = {k: v.p50_ms for k, v in stats.items() if k.startswith("disp/")
                 and k.split("/", 1)[1] not in ("torch-eager", "opencv-dnn")}
    fastest = min(disp_rows.values()) if disp_rows else nan
    loaded = p50(f"disp/{chosen['disp']}") if "disp" in chosen else nan
    pose = p50(f"pose/{chosen['pose']}") if "pose" in chosen else nan
    targets = [Target("depth net: what undemon-infer loads / the fastest backend x precision", loaded / fastest, 1.1,
                      "x", True)]
    if "amx_int8" in flags and disp_size == (256, 512):
        targets.append(Target("depth net p50 (what undemon-infer loads, 256x512, AMX)", loaded, 25.0, "ms", True))
    if any(f in flags for f in ("amx_int8", "amx_bf16", "avx512_bf16")):
        targets.append(Target("depth net p50 / onnxruntime int8", loaded / p50("disp/onnxruntime-int8"), 0.5, "x",
                              True))
    targets += [
        Target("depth net speed-up over PyTorch eager", p50("disp/torch-eager") / loaded, 8.0, "x", False),
        Target("pose net p50 (what undemon-infer loads)", pose, 2.0, "ms", True),
        Target("undemon-infer depth: CPU per image outside the network", e2e.get("outside_ms", nan), 15.0, "ms", True),
        Target("undemon-infer depth: rate / 2-core bound from the stage costs",
               100 * e2e.get("depth_ips", nan) / e2e.get("bound_ips", nan), 85.0, "%", False),
        Target("odometry (pose only)", e2e.get("odometry_fps", nan), 100.0, "frames/s", False),
        Target("import undemon.runtime", import_s, 0.5, "s", True),
        Target("peak RSS of undemon-infer depth", e2e.get("peak_rss_mb", nan), 400.0, "MB", True),
        Target("RSS growth of undemon-infer depth during the run", e2e.get("rss_growth_mb", nan), FLAT_RSS_MB, "MB",
               True),
    ]
    return targets
