"""The machine: CPU description, measured fp32 / int8 GEMM rates, ``import undemon.runtime`` time.

Rates are measured in fresh subprocesses with the thread count pinned through the usual
environment variables (OpenBLAS / MKL / OpenMP), so the result does not depend on this
process's thread pools. fp32: a numpy ``n x n @ n x n`` matmul (2 n^3 FLOP). int8: an
onnxruntime ``MatMulInteger`` (uint8 x int8 -> int32, the kernel family behind ``QLinearConv``).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass

__all__ = ["MachineInfo", "machine_info", "gemm_rate", "import_time", "LoadMeter"]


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
        return f"{self.cpu}, {self.cores} logical cores ({' '.join(self.flags) or 'no AVX-512/VNNI'}); Python {self.python}; {libs}"


def _cpu_model() -> tuple[str, tuple[str, ...]]:
    name, flags = platform.processor() or platform.machine(), set()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and value.strip():
                    name = value.strip()
                elif key.strip() == "flags":
                    flags = set(value.split())
    except OSError:
        pass
    wanted = ("avx2", "avx512f", "avx512_vnni", "avx_vnni", "avx512_bf16", "amx_int8")
    return name, tuple(f for f in wanted if f in flags)


def machine_info() -> MachineInfo:
    """What this machine is (no measurement)."""
    import cv2
    import numpy as np
    import onnxruntime as ort

    cpu, flags = _cpu_model()
    versions = {"numpy": np.__version__, "onnxruntime": ort.__version__, "opencv": cv2.__version__}
    try:
        from importlib.metadata import version

        versions["torch"] = version("torch")
    except Exception:  # noqa: BLE001 - PackageNotFoundError: torch is optional
        pass
    return MachineInfo(cpu, os.cpu_count() or 1, flags, platform.python_version(), versions)


_FP32_GEMM = """
import time, numpy as np
n = {n}
a = np.random.default_rng(0).random((n, n), dtype=np.float32); b = a.T.copy()
a @ b
best = min((lambda t0: (a @ b, time.perf_counter() - t0)[1])(time.perf_counter()) for _ in range({repeat}))
print(2 * n ** 3 / best)
"""

_INT8_GEMM = """
import time, numpy as np, onnx, onnxruntime as ort
from onnx import TensorProto, helper, numpy_helper
n = {n}
w = numpy_helper.from_array(np.random.default_rng(0).integers(-127, 128, (n, n), dtype=np.int8), "w")
g = helper.make_graph([helper.make_node("MatMulInteger", ["a", "w"], ["y"])], "g",
                      [helper.make_tensor_value_info("a", TensorProto.UINT8, [n, n])],
                      [helper.make_tensor_value_info("y", TensorProto.INT32, [n, n])], [w])
m = helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)]); m.ir_version = 8
o = ort.SessionOptions(); o.intra_op_num_threads = {threads}; o.inter_op_num_threads = 1
s = ort.InferenceSession(m.SerializeToString(), o, providers=["CPUExecutionProvider"])
a = np.random.default_rng(1).integers(0, 256, (n, n), dtype=np.uint8)
s.run(None, {{"a": a}})
best = min((lambda t0: (s.run(None, {{"a": a}}), time.perf_counter() - t0)[1])(time.perf_counter()) for _ in range({repeat}))
print(2 * n ** 3 / best)
"""


def _child_env(threads: int) -> dict[str, str]:
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
        env[var] = str(int(threads))
    return env


def gemm_rate(threads: int, precision: str = "fp32", n: int = 4096, repeat: int = 3, timeout: float = 300) -> float:
    """Best-of-``repeat`` GEMM rate in FLOP/s (1 multiply-add = 2 FLOP) on ``threads`` threads.

    Raises:
        RuntimeError: the measuring subprocess failed.
    """
    code = (_FP32_GEMM if precision == "fp32" else _INT8_GEMM).format(n=int(n), repeat=int(repeat), threads=int(threads))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_child_env(threads),
                          timeout=timeout, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"{precision} GEMM measurement failed: {proc.stderr.strip().splitlines()[-1:]}")
    return float(proc.stdout.strip().splitlines()[-1])


def import_time(module: str = "undemon.runtime", repeat: int = 3, timeout: float = 60) -> float:
    """Best-of-``repeat`` wall time (s) of ``import module`` in a fresh interpreter (startup excluded)."""
    code = f"import time; t = time.perf_counter(); import {module}; print(time.perf_counter() - t)"
    best = float("inf")
    for _ in range(repeat):
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, check=False)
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

    def start(self) -> "LoadMeter":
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
