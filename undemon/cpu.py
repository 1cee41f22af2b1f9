"""What this CPU can do, read once from ``/proc/cpuinfo`` (torch-free).

Where the file does not exist (macOS, Windows) the flags are empty and the name is
``platform.processor()``; callers then take their portable paths (fp32, onnxruntime).

oneDNN (inside OpenVINO and PyTorch) can be capped below the CPU's instruction set with
``ONEDNN_MAX_CPU_ISA`` (for example ``AVX2``: a newer CPU then runs as an AVX2-only one does).
``cpu_flags()`` honours the cap, so that the backend and training precision chosen from the flags
are ones the capped library can run.
"""

from __future__ import annotations

import os
import platform
from functools import lru_cache

__all__ = ["BF16_FLAGS", "INT8_FLAGS", "ISA_CAP_ENV", "cpu_flags", "cpu_model_name", "isa_cap"]

#: CPU flags of native bf16 and int8 dot products
BF16_FLAGS = ("amx_bf16", "avx512_bf16")
INT8_FLAGS = ("amx_int8", "avx512_vnni", "avx_vnni")
#: the environment variables oneDNN reads its instruction-set cap from (the first set wins)
ISA_CAP_ENV = ("ONEDNN_MAX_CPU_ISA", "DNNL_MAX_CPU_ISA")
#: oneDNN's cap names from the oldest instruction set to the newest (``ALL``: no cap)
_ISA_LEVELS = ("SSE41", "AVX", "AVX2", "AVX2_VNNI", "AVX2_VNNI_2", "AVX512_CORE", "AVX512_CORE_VNNI",
               "AVX512_CORE_BF16", "AVX512_CORE_FP16", "AVX10_1_512", "AVX512_CORE_AMX", "AVX10_1_512_AMX",
               "AVX512_CORE_AMX_FP16", "AVX10_1_512_AMX_FP16", "AVX10_2_512", "AVX10_2_512_AMX_2", "ALL")
#: the lowest cap that keeps a flag (by prefix; the first match wins); flags not named are kept
_FLAG_LEVELS = (("amx", "AVX512_CORE_AMX"), ("avx512_fp16", "AVX512_CORE_FP16"),
                ("avx512_bf16", "AVX512_CORE_BF16"), ("avx512_vnni", "AVX512_CORE_VNNI"),
                ("avx512", "AVX512_CORE"), ("avx_vnni", "AVX2_VNNI"), ("avx2", "AVX2"))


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


def isa_cap() -> str | None:
    """oneDNN's instruction-set cap from the environment (e.g. "AVX2"), or None for none."""
    for name in ISA_CAP_ENV:
        value = os.environ.get(name, "").strip().upper()
        if value:
            return None if value in ("ALL", "DEFAULT") else value
    return None


def _within(flag: str, cap: str) -> bool:
    """Whether ``flag`` is usable under the oneDNN cap ``cap`` (an unknown cap keeps every flag)."""
    if cap not in _ISA_LEVELS:
        return True
    need = next((level for prefix, level in _FLAG_LEVELS if flag.startswith(prefix)), None)
    return need is None or _ISA_LEVELS.index(need) <= _ISA_LEVELS.index(cap)


def cpu_flags() -> frozenset[str]:
    """The CPU's ISA flags, less those above oneDNN's cap (empty where /proc/cpuinfo does not exist)."""
    flags = _cpuinfo().get("flags", "").split()
    cap = isa_cap()
    return frozenset(f for f in flags if cap is None or _within(f, cap))


def cpu_model_name() -> str:
    """The CPU's model name, e.g. "Intel(R) Xeon(R) Processor"."""
    return _cpuinfo().get("model name") or platform.processor() or platform.machine() or "unknown CPU"
