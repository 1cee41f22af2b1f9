"""What this CPU can do, read once from ``/proc/cpuinfo`` (torch-free).

Where the file does not exist (macOS, Windows) the flags are empty and the name is
``platform.processor()``; callers then take their portable paths (fp32, onnxruntime).
"""

from __future__ import annotations

import platform
from functools import lru_cache

__all__ = ["BF16_FLAGS", "INT8_FLAGS", "cpu_flags", "cpu_model_name"]

#: CPU flags of native bf16 and int8 dot products
BF16_FLAGS = ("amx_bf16", "avx512_bf16")
INT8_FLAGS = ("amx_int8", "avx512_vnni", "avx_vnni")


@lru_cache(maxsize=1)
def _cpuinfo() -> dict[str, str]:
    """The first processor's ``key: value`` lines of /proc/cpuinfo ({} where it does not exist)."""
    fields: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                key, _, value = line.partition(":")
                if not key.strip():  # the blank line after the first processor
                    break
                fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    return fields


def cpu_flags() -> frozenset[str]:
    """The CPU's ISA flags (empty where /proc/cpuinfo does not exist)."""
    return frozenset(_cpuinfo().get("flags", "").split())


def cpu_model_name() -> str:
    """The CPU's model name, e.g. "Intel(R) Xeon(R) Processor"."""
    return _cpuinfo().get("model name") or platform.processor() or platform.machine() or "unknown CPU"
