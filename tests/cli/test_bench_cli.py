"""`undemon-bench`: --quick --json on a tiny export writes the required records; bad options fail in one line."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from undemon.bench.suite import REQUIRED_KEYS
from undemon.cli.bench import main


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


def test_quick_json_records(tiny_int8: Path, tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    result = CliRunner().invoke(main, ["--model", str(tiny_int8), "--quick", "--threads", "1", "--json", str(out),
                                       "--work", str(tmp_path / "work")])
    assert result.exit_code == 0, result.output
    records = json.loads(out.read_text())
    assert isinstance(records, list) and records
    assert all(set(REQUIRED_KEYS) <= set(r) for r in records)
    latency = {(r["model"], r["runtime"]): r for r in records if r["p50_ms"] is not None}
    for key in (("disp", "ort-fp32"), ("disp", "ort-int8"), ("pose", "ort-fp32")):
        r = latency[key]
        assert (r["height"], r["width"], r["threads"], r["runs"]) == (128, 256, 1, 3)
        assert 0 < r["min_ms"] <= r["p50_ms"] <= r["p90_ms"]
    assert latency[("disp", "ort-int8")]["file"] == "disp_int8.onnx"
    # OpenCV dnn and torch: measured, or reported as skipped with a reason (never a crash)
    for runtime in ("opencv-dnn", "torch-eager"):
        rows = [r for r in records if r["model"] == "disp" and r["runtime"] == runtime]
        assert len(rows) == 1 and (rows[0]["p50_ms"] is not None or rows[0]["skipped"])
    flops = next(r for r in records if r["runtime"] == "flops" and r["model"] == "disp")
    assert flops["gflop"] > 0 and flops["floor_fp32_ms"] > flops["floor_int8_ms"] > 0
    e2e = next(r for r in records if r["runtime"] == "undemon-infer depth")
    assert e2e["runs"] == 4 and e2e["images_per_s"] > 0 and e2e["peak_rss_mb"] > 20
    odo = next(r for r in records if r["runtime"] == "undemon-infer odometry")
    assert odo["runs"] == 5 and odo["frames_per_s"] > 0
    assert next(r for r in records if r["model"] == "runtime")["seconds"] > 0
    gemm = {r["runtime"]: r["gflops"] for r in records if r["runtime"].startswith("gemm-")}
    assert set(gemm) == {"gemm-fp32", "gemm-int8"} and min(gemm.values()) > 0
    text = result.output
    assert "p50 ms" in text and "targets (issue 6):" in text and "import undemon.runtime" in text
    assert "depth net ORT int8 p50" in text and ("[met]" in text or "[missed]" in text)


def test_only_some_runtimes_and_no_int8(tiny_model_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "b.json"
    result = CliRunner().invoke(main, ["--model", str(tiny_model_dir), "--quick", "--no-end-to-end",
                                       "--runtime", "ort-fp32", "--runtime", "ort-int8", "--json", str(out)])
    assert result.exit_code == 0, result.output
    records = json.loads(out.read_text())
    runtimes = {(r["model"], r["runtime"]) for r in records if r["p50_ms"] is not None}
    assert runtimes == {("disp", "ort-fp32"), ("pose", "ort-fp32")}
    skipped = [r for r in records if r.get("skipped")]
    assert {r["model"] for r in skipped} == {"disp", "pose"} and all("int8" in r["skipped"] for r in skipped)
    assert not any(r["runtime"].startswith("undemon-infer") for r in records)
    assert "[n/a]" in result.output  # end-to-end targets not measured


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
    for word in ("--random-init", "--json", "round robin", "opencv-dnn", "p50", "1242x375", "--quick"):
        assert word in result.output


BLOCK = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("torch", "onnx"):
            raise ImportError(name + " is blocked in this test")
        return None
sys.meta_path.insert(0, Block())
from undemon.cli.bench import main
main()
"""


def test_runs_without_torch_and_onnx(tiny_int8: Path, tmp_path: Path) -> None:
    """The runtime's dependencies suffice: torch rows are skipped with a reason, FLOPs still counted."""
    import subprocess
    import sys

    out = tmp_path / "b.json"
    proc = subprocess.run([sys.executable, "-c", BLOCK, "--model", str(tiny_int8), "--quick", "--no-end-to-end",
                           "--json", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    records = json.loads(out.read_text())
    torch_rows = [r for r in records if r["runtime"] == "torch-eager"]
    assert torch_rows and all("not installed" in r["skipped"] for r in torch_rows)
    assert next(r for r in records if r["runtime"] == "flops" and r["model"] == "disp")["gflop"] > 0
    assert {(r["model"], r["runtime"]) for r in records if r["p50_ms"] is not None} >= {
        ("disp", "ort-fp32"), ("disp", "ort-int8"), ("pose", "ort-fp32")}
