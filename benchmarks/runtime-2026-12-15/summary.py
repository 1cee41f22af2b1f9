"""Side-by-side table of undemon-bench runs (their --json records): the figures the performance targets judge.

    python benchmarks/runtime-2026-12-15/summary.py RUN.json [RUN.json ...] > summary.md

One column per run, one row per figure, read from the records as undemon-bench wrote them; the
last rows give each run's host speed (its own fastest onnxruntime fp32 GEMM probe), since this
shared machine's speed moves by a third between runs minutes apart.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _row(records: list[dict], model: str | None, runtime: str) -> dict | None:
    """The record of ``runtime`` for ``model`` (None: any model)."""
    return next((r for r in records if (model is None or r.get("model") == model) and r.get("runtime") == runtime),
                None)


def _p50(records: list[dict], model: str, runtime: str) -> float | None:
    r = _row(records, model, runtime)
    return None if r is None or r.get("p50_ms") is None else float(r["p50_ms"])


def _loaded(records: list[dict], model: str) -> str:
    """The runtime name undemon-infer loads for ``model`` ("openvino-int8")."""
    choice = _row(records, None, "auto-choice")
    return "" if choice is None else str(choice["choice"].get(model, ""))


def figures(records: list[dict]) -> dict[str, str]:
    out: dict[str, str] = {}
    disp, pose = _loaded(records, "disp"), _loaded(records, "pose")
    d = _p50(records, "disp", disp)
    fastest = min(v for v in (_p50(records, "disp", r["runtime"]) for r in records if r.get("model") == "disp")
                  if v is not None)
    out["DispNet p50 ms (what undemon-infer loads)"] = f"{d:.2f} ({disp})"
    out["... / the fastest backend x precision"] = f"{d / fastest:.2f}x"
    ort8 = _p50(records, "disp", "onnxruntime-int8")
    out["... / onnxruntime int8"] = f"{d / ort8:.2f}x" if ort8 else "-"
    eager = _p50(records, "disp", "torch-eager")
    out["PyTorch eager / it"] = f"{eager / d:.1f}x" if eager else "-"
    p = _p50(records, "pose", pose)
    out["PoseNet p50 ms (what undemon-infer loads)"] = f"{p:.2f} ({pose})"
    depth = _row(records, "disp", "undemon-infer depth")
    if depth:
        stages = depth["stage_cpu_ms"]
        out["depth: CPU ms per image outside the network"] = (
            f"{depth['outside_network_ms']:.1f} (" + ", ".join(f"{k} {v:.1f}" for k, v in stages.items()
                                                                if k != "network") + ")")
        rate, bound = depth["images_per_s"], depth["bound_images_per_s"]
        out["depth: images/s / the 2-core bound"] = f"{rate:.1f} / {bound:.1f} = {100 * rate / bound:.0f}%"
    decode = _row(records, "disp", "png decode")
    if decode:
        out["PNG decode CPU ms (decoders alternating)"] = ", ".join(
            f"{k.split()[0]} {v:.2f}" for k, v in decode["decode_cpu_ms"].items())
    odo = _row(records, "pose", "undemon-infer odometry")
    if odo:
        out["odometry frames/s (pose network only)"] = f"{odo['frames_per_s']:.1f}"
    gemm = _row(records, None, "gemm-onnxruntime-fp32")
    if gemm:
        out["host speed: onnxruntime fp32 GEMM GFLOP/s"] = f"{gemm['gflops']:.0f}"
    load = _row(records, None, "load-during-latency")
    if load:
        out["other processes during the latency loop (cores)"] = f"{load['other_cores']:.2f}"
    return out


def main(paths: list[str]) -> None:
    runs = [(Path(p).stem, json.loads(Path(p).read_text())) for p in paths]
    table = [figures(records) for _, records in runs]
    keys = list(dict.fromkeys(k for t in table for k in t))
    print("| figure | " + " | ".join(name for name, _ in runs) + " |")
    print("|---|" + "---|" * len(runs))
    for k in keys:
        print(f"| {k} | " + " | ".join(t.get(k, "-") for t in table) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
