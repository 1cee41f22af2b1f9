"""`undemon-serve` start-up as a real process: a missing or broken model folder, a port in use, an
empty token, no serve extra: one line ``error: ...`` and an exit code, never a traceback."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

from import_blocker import block_source
from serve_process import SERVE_WITHOUT_TORCH
from undemon.cli.serve import main


def run_serve(*args: str, prefix: str = "", env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", prefix + SERVE_WITHOUT_TORCH, "--port", "0", *args],
                          capture_output=True, text=True, timeout=120, env=env)


def one_error_line(proc: subprocess.CompletedProcess, code: int) -> str:
    """The one ``error:`` line, last on stderr (OpenVINO's native parser logs lines of its own
    above it for a file that is not ONNX, as under ``undemon-infer``)."""
    assert proc.returncode == code, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert [ln for ln in lines if ln.startswith("error: ")] == lines[-1:], proc.stderr
    assert "Traceback" not in proc.stderr and "serving on" not in proc.stderr
    return lines[-1]


def test_missing_model_folder_exits_2(tmp_path: Path) -> None:
    line = one_error_line(run_serve("--model", str(tmp_path / "nope")), 2)
    assert str(tmp_path / "nope") in line


def test_broken_model_folder_exits_2(tmp_path: Path) -> None:
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "disp.onnx").write_bytes(b"this is not an onnx file" * 10)
    (broken / "pose.onnx").write_bytes(b"")
    line = one_error_line(run_serve("--model", str(broken)), 2)
    assert "disp.onnx" in line or "pose.onnx" in line
    (tmp_path / "empty").mkdir()
    one_error_line(run_serve("--model", str(tmp_path / "empty")), 2)


def test_port_in_use_exits_3() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        proc = subprocess.run([sys.executable, "-c", SERVE_WITHOUT_TORCH, "--port", str(port)], capture_output=True,
                              text=True, timeout=120)
    assert "cannot listen there" in one_error_line(proc, 3)


def test_empty_token_exits_2() -> None:
    assert "empty" in one_error_line(run_serve("--token", " "), 2)


def test_without_the_serve_extra_it_names_the_extra() -> None:
    line = one_error_line(run_serve(prefix=block_source("starlette", "uvicorn")), 2)
    assert 'pip install "undemon[serve]"' in line and "starlette" in line


def test_help_and_version() -> None:
    from click.testing import CliRunner

    result = CliRunner().invoke(main, ["--help"])
    assert result.exit_code == 0
    for word in ("/depth", "/odometry", "/odometry/stream", "/metrics", "127.0.0.1", "UNDEMON_SERVE_TOKEN", "503",
                 "--cors-origin", "exit code 2"):
        assert word in result.output, word
    from undemon import __version__

    version = CliRunner().invoke(main, ["--version"])
    assert version.exit_code == 0 and version.output.strip().endswith(__version__)
