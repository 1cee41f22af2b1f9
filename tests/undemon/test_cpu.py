"""The CPU's flags as the runtime sees them, with and without oneDNN's instruction-set cap."""

from __future__ import annotations

import subprocess
import sys

import pytest

from undemon import cpu

ZEN5 = ("fpu sse4_2 avx avx2 fma avx_vnni avx512f avx512dq avx512bw avx512vl avx512_vnni avx512_bf16 "
        "avx512_vbmi2")
SAPPHIRE_RAPIDS = ZEN5 + " avx512_fp16 amx_bf16 amx_int8 amx_tile"


@pytest.fixture
def cpuinfo(monkeypatch: pytest.MonkeyPatch):
    """Set the flags /proc/cpuinfo would give; clear any cap the environment has."""
    for name in cpu.ISA_CAP_ENV:
        monkeypatch.delenv(name, raising=False)

    def use(flags: str) -> None:
        monkeypatch.setattr(cpu, "_cpuinfo", lambda: {"flags": flags, "model name": "test CPU"})
    return use


def test_no_cap_keeps_every_flag(cpuinfo, monkeypatch: pytest.MonkeyPatch) -> None:
    cpuinfo(SAPPHIRE_RAPIDS)
    assert cpu.cpu_flags() == frozenset(SAPPHIRE_RAPIDS.split())
    for value in ("ALL", "default"):
        monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", value)
        assert cpu.cpu_flags() == frozenset(SAPPHIRE_RAPIDS.split())


@pytest.mark.parametrize(("cap", "kept", "dropped"), [
    ("AVX2", {"avx2", "fma", "sse4_2"}, {"avx_vnni", "avx512f", "avx512_vnni", "avx512_bf16", "amx_bf16"}),
    ("avx2_vnni", {"avx2", "avx_vnni"}, {"avx512f", "avx512_vnni", "amx_int8"}),
    ("AVX512_CORE", {"avx512f", "avx512bw"}, {"avx512_vnni", "avx512_bf16", "amx_bf16"}),
    ("AVX512_CORE_VNNI", {"avx512_vnni"}, {"avx512_bf16", "avx512_fp16", "amx_int8"}),
    ("AVX512_CORE_BF16", {"avx512_bf16"}, {"avx512_fp16", "amx_bf16"}),
    ("AVX512_CORE_AMX", {"amx_bf16", "amx_int8", "avx512_fp16"}, set()),
])
def test_cap_drops_the_flags_above_it(cpuinfo, monkeypatch: pytest.MonkeyPatch, cap: str, kept: set[str],
                                      dropped: set[str]) -> None:
    cpuinfo(SAPPHIRE_RAPIDS)
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", cap)
    flags = cpu.cpu_flags()
    assert kept <= flags and not dropped & flags


def test_the_older_variable_name_is_read_too(cpuinfo, monkeypatch: pytest.MonkeyPatch) -> None:
    cpuinfo(ZEN5)
    monkeypatch.setenv("DNNL_MAX_CPU_ISA", "AVX2")
    assert "avx512_bf16" not in cpu.cpu_flags() and "avx2" in cpu.cpu_flags()


def test_capped_process_chooses_what_an_avx2_cpu_chooses() -> None:
    """The runtime's choice in a child process under the cap: no bf16, no VNNI, whatever this CPU has."""
    code = ("from undemon.runtime.backends import choose, native_bf16;"
            "c = choose(has_int8_file=False, openvino=True); print(c.precision, native_bf16())")
    env = {"ONEDNN_MAX_CPU_ISA": "AVX2", "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["fp32", "False"]
