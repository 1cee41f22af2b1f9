"""The machine: CPU description, library versions, ``import undemon.runtime`` time, other load.

(GEMM rates per backend: ``undemon.bench.gemm``.)
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass

from undemon.cpu import cpu_flags, cpu_model_name

__all__ = ["MachineInfo", "machine_info", "import_time", "LoadMeter"]


@dataclass(frozen=True)
class MachineInfo:
    """CPU model, logical cores, ISA flags that matter for int8, library versions."""

    cpu: str
    cores: int
    flags: tuple[str, ...]
    python: str
    versions: dict[str, str]

    def describe(self) -> str:
        """One line."""
        libs = ", ".join(f"{k} {v}" for k, v in self.versions.items())
        flags = " ".join(self.flags) or "no AVX-512/VNNI"
        return f"{self.cpu}, {self.cores} logical cores ({flags}); Python {self.python}; {libs}"


def _cpu_model() -> tuple[str, tuple[str, ...]]:
    flags = cpu_flags()
    wanted = ("avx2", "avx512f", "avx512_vnni", "avx_vnni", "avx512_bf16", "amx_bf16", "amx_int8")
    return cpu_model_name(), tuple(f for f in wanted if f in flags)


def machine_info() -> MachineInfo:
    """What this machine is (no measurement)."""
    import cv2
    import numpy as np
    import onnxruntime as ort

    cpu, flags = _cpu_model()
    versions = {"numpy": np.__version__, "onnxruntime": ort.__version__, "opencv": cv2.__version__}
    from importlib.metadata import PackageNotFoundError, version

    for name in ("openvino", "torch"):  # optional
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            pass
    return MachineInfo(cpu, os.cpu_count() or 1, flags, platform.python_version(), versions)


def import_time(module: str = "undemon.runtime", repeat: int = 3, timeout: float = 60) -> float:
    """Best-of-``repeat`` wall time (s) of ``import module`` in a fresh interpreter (startup excluded)."""
    code = f"import time; t = time.perf_counter(); import {module}; print(time.perf_counter() - t)"
    best = float("inf")
    for _ in range(repeat):
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout,
                              check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"import {module} failed: {proc.stderr.strip().splitlines()[-1:]}")
        best = min(best, float(proc.stdout.strip().splitlines()[-1]))
    return best


def _busy_seconds() -> float | None:
    """CPU time (s) all processes have spent busy since boot (``/proc/stat``), None without it."""
    try:
        with open("/proc/stat", encoding="ascii") as handle:
            fields = handle.readline().split()[1:]
    except OSError:
        return None
    ticks = [int(v) for v in fields]
    idle = ticks[3] + (ticks[4] if len(ticks) > 4 else 0)  # idle + iowait
    return (sum(ticks[:8]) - idle) / os.sysconf("SC_CLK_TCK")


class LoadMeter:
    """How many cores *other* processes kept busy between ``start()`` and ``cores()``: all busy
    CPU time (``/proc/stat``) minus this process's and its children's (``os.times``), per second."""

    def start(self) -> LoadMeter:
        self._busy, self._own, self._t = _busy_seconds(), self._own_seconds(), time.perf_counter()
        return self

    @staticmethod
    def _own_seconds() -> float:
        t = os.times()
        return t.user + t.system + t.children_user + t.children_system

    def cores(self) -> float:
        """Mean number of cores used by other processes since ``start()`` (NaN without /proc)."""
        busy = _busy_seconds()
        if busy is None or self._busy is None:
            return float("nan")
        wall = max(time.perf_counter() - self._t, 1e-9)
        return max(0.0, (busy - self._busy) - (self._own_seconds() - self._own)) / wall
