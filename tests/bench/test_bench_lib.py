"""Benchmark library: FLOP count vs the torch modules, round-robin timing, RSS sampling, targets."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from undemon.bench.flops import count_flops_file
from undemon.bench.gemm import gemm_rate
from undemon.bench.onnx_bytes import conv_model, gemm_model
from undemon.bench.processes import run_measured
from undemon.bench.runners import Skipped, backend_runner, opencv_runner
from undemon.bench.stats import summarize, time_blocks
from undemon.bench.targets import Target


def _torch_macs(module, x) -> int:
    """MACs of every Conv2d / Linear in a forward pass, from torch's own shapes."""
    import torch

    total = 0

    def hook(m, _inp, out) -> None:
        nonlocal total
        if isinstance(m, torch.nn.Conv2d):
            total += out.numel() * (m.in_channels // m.groups) * m.kernel_size[0] * m.kernel_size[1]
        else:
            total += out.numel() * m.in_features

    handles = [m.register_forward_hook(hook) for m in module.modules()
               if isinstance(m, (torch.nn.Conv2d, torch.nn.Linear))]
    with torch.no_grad():
        module(x)
    for h in handles:
        h.remove()
    return total


def test_flops_match_the_torch_networks(tiny_model_dir: Path, tiny_checkpoint: Path) -> None:
    import torch

    from undemon.train.checkpoint import build_networks, load_checkpoint

    disp, pose = build_networks(load_checkpoint(tiny_checkpoint)["config"])
    macs_disp = _torch_macs(disp.eval(), torch.zeros(1, 3, 128, 256))
    macs_pose = _torch_macs(pose.eval(), torch.zeros(1, 9, 128, 256))
    layers = count_flops_file(tiny_model_dir / "disp.onnx")
    assert sum(layer.macs for layer in layers) == macs_disp
    assert sum(layer.flops for layer in count_flops_file(tiny_model_dir / "pose.onnx")) == 2 * macs_pose
    assert all(layer.op == "Conv" for layer in layers) and len(layers) == 32  # 14 enc + 14 dec + 4 heads


def test_blocks_rotate_settle_and_stats() -> None:
    calls: list[str] = []
    runners = {name: (lambda n=name: calls.append(n)) for name in ("a", "b", "c")}
    timing = time_blocks(runners, runs=4, block=2, settle=0.01, warmup=1, warm_ms=0)
    # warm-up once each; then per round one untimed + 2 timed calls per runner, the order rotating
    assert calls[:3] == ["a", "b", "c"]
    blocks = [calls[i:i + 3] for i in range(3, len(calls), 3)]
    assert [b[0] for b in blocks] == ["a", "b", "c", "b", "c", "a"] and all(len(set(b)) == 1 for b in blocks)
    assert set(timing.stats) == {"a", "b", "c"} and all(s.runs == 4 for s in timing.stats.values())
    assert all(v >= 0 for v in timing.spin_ms.values()) and timing.block == 2
    s = summarize([0.003, 0.001, 0.002, 0.010])
    assert (s.min_ms, s.p50_ms, s.runs) == (pytest.approx(1.0), pytest.approx(2.5), 4)
    assert s.p90_ms == pytest.approx(np.percentile([3, 1, 2, 10], 90))
    with pytest.raises(ValueError):
        summarize([])


def test_each_block_is_warmed_up_for_its_milliseconds() -> None:
    import time

    calls: list[float] = []

    def two_ms() -> None:
        calls.append(time.perf_counter())
        time.sleep(0.002)

    timing = time_blocks({"r": two_ms}, runs=3, block=3, settle=0.01, warmup=0, warm_ms=12)
    assert timing.warm_ms == 12 and timing.stats["r"].runs == 3
    untimed = len(calls) - 3
    starts = [t - calls[0] for t in calls]
    # untimed calls until 12 ms have passed by the clock, however long a 2 ms sleep takes on a loaded
    # machine (it counted 5-8 calls: 4 at load 9), then the block
    assert untimed >= 1 and starts[untimed - 1] < 0.012 <= starts[untimed] + 0.001, (untimed, starts)
    big: list[int] = []
    time_blocks({"big": lambda: (big.append(1), time.sleep(0.03))}, runs=2, block=2, settle=0.01, warmup=0,
                warm_ms=12)
    assert len(big) == 3  # a call longer than warm_ms: one untimed call, then the block of 2


def test_spin_check_sees_a_thread_that_keeps_spinning() -> None:
    import threading
    import time

    stop = threading.Event()

    def spin() -> None:  # a runner that leaves a busy thread behind (like a spinning pool)
        def burn() -> None:
            end = time.perf_counter() + 0.6
            while time.perf_counter() < end and not stop.is_set():
                pass
        threading.Thread(target=burn, daemon=True).start()

    def busy_thread_cpu_ms(seconds: float) -> float:
        """CPU ms a busy thread gets here in ``seconds`` now (a share of a core: less on a loaded machine)."""
        def burn_until(end: float) -> None:
            while time.perf_counter() < end:
                pass

        thread = threading.Thread(target=burn_until, args=(time.perf_counter() + seconds,))
        cpu0 = time.process_time()
        thread.start()
        thread.join()
        return 1000.0 * (time.process_time() - cpu0)

    reference = busy_thread_cpu_ms(0.15)  # the spin check's window: the second half of the 0.3 s pause
    timing = time_blocks({"spinner": spin, "quiet": lambda: None}, runs=2, block=1, settle=0.3, warmup=0)
    stop.set()
    # the spinner's thread is seen burning for a good part of what a busy thread gets now (it was
    # "> 10 ms", which a busy thread at nice 15 and load 9 does not get in 0.15 s)
    assert timing.spin_ms["spinner"] > 0.25 * reference, (timing.spin_ms, reference)
    assert timing.spin_ms["quiet"] < timing.spin_ms["spinner"]


def test_handwritten_onnx_probes_are_valid_and_compute_the_product(tmp_path: Path) -> None:
    import onnx
    import onnxruntime as ort

    for data in (gemm_model("fp32", 16), gemm_model("int8-integer", 16), gemm_model("int8-qdq", 16),
                 conv_model("fp32", 8, 4, 6), conv_model("int8-qdq", 8, 4, 6)):
        onnx.checker.check_model(onnx.load_from_string(data), full_check=True)
    model = onnx.load_from_string(gemm_model("fp32", 16, seed=3))
    w = onnx.numpy_helper.to_array(model.graph.initializer[0])
    x = np.random.default_rng(0).random((16, 16), dtype=np.float32)
    session = ort.InferenceSession(gemm_model("fp32", 16, seed=3), providers=["CPUExecutionProvider"])
    got = session.run(None, {"x": x})[0]
    np.testing.assert_allclose(got, x @ w, rtol=1e-5, atol=1e-5)
    rate, probe, rates = gemm_rate("onnxruntime", "int8", 1, ["mm:128", "conv:16:8:8"], repeat=2)
    assert rate == max(rates.values()) > 0 and probe in rates and set(rates) == {"mm:128", "conv:16:8:8"}
    with pytest.raises(RuntimeError, match="GEMM measurement failed"):
        gemm_rate("nobackend", "fp32", 1, ["mm:16"])


def test_rss_sampling_sees_a_child_allocate(tmp_path: Path) -> None:
    code = ("import time, numpy as np; time.sleep(0.4); a = np.ones(60_000_000 // 8); time.sleep(0.8); "
            "b = np.ones(60_000_000 // 8); time.sleep(0.8)")
    run = run_measured([sys.executable, "-c", code])
    assert len(run.samples) >= 20, run.samples
    assert run.peak_rss_mb > 120  # two 60 MB arrays
    growth = run.rss_growth_mb()
    assert growth is not None and growth > 30  # it grew in the second half
    with pytest.raises(RuntimeError, match="exit 3"):
        run_measured([sys.executable, "-c", "import sys; sys.exit(3)"])


def test_unreadable_models_are_skipped_not_fatal(tmp_path: Path) -> None:
    bad = tmp_path / "disp.onnx"
    bad.write_bytes(b"not onnx")
    x = np.zeros((1, 3, 128, 256), np.float32)
    for r in (backend_runner("disp", bad, x, 1, "onnxruntime", "fp32"), opencv_runner("disp", bad, x, 1)):
        assert isinstance(r, Skipped) and r.reason


def test_target_lines() -> None:
    assert Target("x", 30.0, 35.0, "ms", True).line().startswith("[met]")
    missed = Target("x", 42.0, 35.0, "ms", True).line()
    assert missed.startswith("[missed]") and "by 7 ms (20%)" in missed
    assert Target("y", 4.0, 5.0, "x", False).met is False
    assert Target("z", float("nan"), 1.0, "s", True).line().startswith("[n/a]")


def test_torch_rows_rebuild_the_same_network(tiny_model_dir: Path) -> None:
    """torch-eager runs the export's own weights (shared/deduplicated initializers included)."""
    import onnxruntime as ort
    import torch

    from undemon.bench.runners import Runner, torch_runner

    for kind, channels in (("disp", 3), ("pose", 9)):
        path = tiny_model_dir / f"{kind}.onnx"
        x = np.random.default_rng(1).random((1, channels, 128, 256), dtype=np.float32)
        runner = torch_runner(kind, path, x, 1)
        assert isinstance(runner, Runner), runner
        got = runner.fn()
        sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        ref = sess.run(None, {sess.get_inputs()[0].name: x})[0]
        np.testing.assert_allclose(got.numpy() if isinstance(got, torch.Tensor) else got, ref, rtol=1e-4, atol=1e-6)
