"""`undemon-bench`: --quick --json on a tiny export writes the required records; bad options fail in one line."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from import_blocker import blocking_env
from undemon.bench.suite import NOT_JUDGED, REQUIRED_KEYS
from undemon.cli.bench import main
from undemon.runtime.backends import openvino_available


@pytest.fixture(scope="module")
def tiny_int8(tiny_model_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the shared tiny export with disp_int8.onnx (calibrated on synthetic frames)."""
    from undemon.bench.prepare import synthetic_frames
    from undemon.export.quantize import quantize_export

    root = tmp_path_factory.mktemp("bench_model")
    model = root / "model"
    shutil.copytree(tiny_model_dir, model)
    synthetic_frames(root / "calib", 8, 128, 256, seed=2)
    quantize_export(model, root / "calib", count=6, held_out=2)
    return model


@pytest.mark.slow
def test_quick_json_records(tiny_int8: Path, tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    result = CliRunner().invoke(main, ["--model", str(tiny_int8), "--quick", "--threads", "1", "--json", str(out),
                                       "--work", str(tmp_path / "work")])
    assert result.exit_code == 0, result.output
    records = json.loads(out.read_text())
    assert isinstance(records, list) and records
    assert all(set(REQUIRED_KEYS) <= set(r) for r in records)
    latency = {(r["model"], r["runtime"]): r for r in records if r["p50_ms"] is not None}
    keys = [("disp", "onnxruntime-fp32"), ("disp", "onnxruntime-int8"), ("pose", "onnxruntime-fp32")]
    if openvino_available():
        keys += [("disp", "openvino-fp32"), ("disp", "openvino-bf16"), ("disp", "openvino-int8"),
                 ("pose", "openvino-bf16")]
    for key in keys:
        r = latency[key]
        assert (r["height"], r["width"], r["threads"], r["runs"]) == (128, 256, 1, 3)
        assert 0 < r["min_ms"] <= r["p50_ms"] <= r["p90_ms"]
        assert r["floor_ms"] > 0 and r["spin_ms"] >= 0
        assert r["floor_beaten"] is (r["min_ms"] < r["floor_ms"])  # the verdict follows the two figures
    assert latency[("disp", "onnxruntime-int8")]["file"] == "disp_int8.onnx"
    assert sum(r["chosen_by_auto"] for r in latency.values() if r["model"] == "disp") == 1
    skipped = {(r["model"], r["runtime"]): r["skipped"] for r in records if r.get("skipped")}
    assert "no bf16 path" in skipped[("disp", "onnxruntime-bf16")]
    # OpenCV dnn and torch: measured, or reported as skipped with a reason (never a crash)
    for runtime in ("opencv-dnn", "torch-eager"):
        rows = [r for r in records if r["model"] == "disp" and r["runtime"] == runtime]
        assert len(rows) == 1 and (rows[0]["p50_ms"] is not None or rows[0]["skipped"])
    flops = next(r for r in records if r["runtime"] == "flops" and r["model"] == "disp")
    assert flops["gflop"] > 0
    e2e = next(r for r in records if r["runtime"] == "undemon-infer depth")
    assert e2e["runs"] == 4 and e2e["images_per_s"] > 0 and e2e["peak_rss_mb"] > 20
    assert set(e2e["stage_cpu_ms"]) == {"decode", "resize", "network", "depth", "write npy", "write color"}
    assert e2e["bound_images_per_s"] > 0 and 0 < e2e["outside_network_ms"] < sum(e2e["stage_cpu_ms"].values())
    odo = next(r for r in records if r["runtime"] == "undemon-infer odometry")
    assert odo["runs"] == 5 and odo["frames_per_s"] > 0
    assert next(r for r in records if r["runtime"] == "import")["seconds"] > 0
    gemm = {r["runtime"]: r["gflops"] for r in records if r["runtime"].startswith("gemm-")}
    assert {"gemm-numpy-fp32", "gemm-onnxruntime-fp32", "gemm-onnxruntime-int8"} <= set(gemm)
    assert min(gemm.values()) > 0
    text = result.output
    assert "p50 ms" in text and "performance targets:" in text and "import undemon.runtime" in text
    assert "method: " in text and "spin-waiting" in text and "undemon-infer loads: backend: " in text
    _targets_not_judged(text)


def _targets_not_judged(text: str) -> None:
    """A --quick run says that it judges no target, and gives no verdict (met, missed, n/a)."""
    assert f"performance targets: {NOT_JUDGED}" in text.splitlines()
    assert not any(v in text for v in ("[met]", "[missed]", "[n/a]")), text


def test_only_some_runtimes_and_no_int8(tiny_model_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "b.json"
    result = CliRunner().invoke(main, ["--model", str(tiny_model_dir), "--quick", "--no-end-to-end",
                                       "--backend", "onnxruntime", "--json", str(out)])
    assert result.exit_code == 0, result.output
    records = json.loads(out.read_text())
    runtimes = {(r["model"], r["runtime"]) for r in records if r["p50_ms"] is not None}
    assert runtimes == {("disp", "onnxruntime-fp32"), ("pose", "onnxruntime-fp32")}
    skipped = [r for r in records if r.get("skipped")]
    assert {r["model"] for r in skipped} == {"disp", "pose"}
    assert all("int8" in r["skipped"] or "bf16" in r["skipped"] for r in skipped)
    assert not any(r["runtime"].startswith("undemon-infer") for r in records)
    _targets_not_judged(result.output)


def test_a_full_run_judges_the_targets(tiny_model_dir: Path, tmp_path: Path) -> None:
    """The control: the same small run without --quick (--runs etc. given) gives verdicts; the
    end-to-end targets are not measured here, so they read n/a."""
    result = CliRunner().invoke(main, ["--model", str(tiny_model_dir), "--runs", "2", "--warmup", "0",
                                       "--no-profile", "--no-end-to-end", "--runtime", "onnxruntime-fp32",
                                       "--threads", "1", "--work", str(tmp_path)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    at = lines.index("performance targets:")
    verdicts = [ln.split()[0] for ln in lines[at + 1:] if ln.startswith("  [")]
    assert verdicts and set(verdicts) <= {"[met]", "[missed]", "[n/a]"} and "[n/a]" in verdicts
    assert NOT_JUDGED not in result.output


@pytest.mark.parametrize("args, message", [
    (["--model", "nowhere"], "no disp.onnx"),
    (["--random-init", "--model", "x"], "exclude each other"),
    (["--random-init", "--height", "200"], "multiples of 128"),
])
def test_bad_options_fail_in_one_line(args: list[str], message: str, tmp_path: Path) -> None:
    result = CliRunner().invoke(main, [*args, "--quick", "--work", str(tmp_path)])
    assert result.exit_code == 2
    assert message in result.output and "Traceback" not in result.output


def test_help_explains_the_figures() -> None:
    result = CliRunner().invoke(main, ["--help"])
    assert result.exit_code == 0
    for word in ("--random-init", "--json", "interleaved blocks", "spin-waiting", "opencv-dnn", "openvino-bf16",
                 "p50", "1242x375", "--quick", "--backend", "--precision"):
        assert word in result.output


@pytest.mark.slow
def test_runs_without_torch_and_onnx(tiny_int8: Path, tmp_path: Path) -> None:
    """A real process, and every process it starts (GEMM probes, the end-to-end jobs), where the
    train extra (torch, onnx, onnxscript, scikit-image) cannot be imported, as after a plain
    ``pip install .``: the runtime's dependencies suffice (the synthetic frames use procedural
    textures), torch rows are skipped with a reason, FLOPs and GEMM floors still measured."""
    import subprocess
    import sys

    out = tmp_path / "b.json"
    env = blocking_env(tmp_path / "block", "torch", "onnx", "onnxscript", "skimage")
    for name in ("onnx", "skimage"):
        check = subprocess.run([sys.executable, "-c", f"import {name}"], capture_output=True, text=True, env=env)
        assert check.returncode != 0 and "blocked" in check.stderr  # the child really lacks them
    proc = subprocess.run([sys.executable, "-m", "undemon.cli.bench", "--model", str(tiny_int8), "--quick",
                           "--json", str(out)], capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    records = json.loads(out.read_text())
    torch_rows = [r for r in records if r["runtime"] == "torch-eager"]
    assert torch_rows and all("not installed" in r["skipped"] for r in torch_rows)
    assert next(r for r in records if r["runtime"] == "flops" and r["model"] == "disp")["gflop"] > 0
    assert {(r["model"], r["runtime"]) for r in records if r["p50_ms"] is not None} >= {
        ("disp", "onnxruntime-fp32"), ("disp", "onnxruntime-int8"), ("pose", "onnxruntime-fp32")}
    assert "gemm-onnxruntime-int8" in {r["runtime"] for r in records}  # without the onnx package
    assert "gemm-torch-fp32" not in {r["runtime"] for r in records}
    assert next(r for r in records if r["runtime"] == "undemon-infer depth")["images_per_s"] > 0


def test_sigterm_exits_143_and_keeps_the_records(tiny_model_dir: Path, tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "b.json"
    proc = subprocess.Popen([sys.executable, "-m", "undemon.cli.bench", "--model", str(tiny_model_dir), "--runs",
                             "100000", "--no-end-to-end", "--no-profile", "--json", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    lines = []
    for line in proc.stdout:  # wait until the timing loop runs
        lines.append(line)
        if line.startswith("disp:") or time.monotonic() > deadline:
            break
    time.sleep(3)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "interrupted (SIGTERM)" in err and "Traceback" not in err
    records = json.loads(out.read_text())
    assert any(r["runtime"] == "flops" for r in records)
