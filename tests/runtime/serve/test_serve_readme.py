"""The README's "Service: undemon-serve" commands run as written against a real server: the curl
calls (where curl is installed) and the WebSocket snippet, whose path length is the CLI's."""

from __future__ import annotations

import functools
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from serve_process import ServerProcess, server_fixture

ROOT = Path(__file__).resolve().parents[3]


def _section() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return text.split("## Service: undemon-serve", 1)[1].split("\n## ", 1)[0]


server = server_fixture("--workers", "1")


@functools.lru_cache(maxsize=1)
def _cli_path_length() -> str:
    """The path length (m, as printed) of ``undemon-infer odometry`` on the sample's frames, run here.

    The frames alone, as the server receives them: without the sequence's calib.txt both take the
    model's training camera fitted to the frames (the geometric steps use the camera). Run on this
    machine, because the depth network's int8 kernels, and so the geometric steps, differ a little
    between CPUs (11.40 m with VNNI, 11.29 m as an AVX2-only CPU, with calib.txt)."""
    with tempfile.TemporaryDirectory() as tmp:
        frames = Path(tmp) / "frames"
        shutil.copytree(ROOT / "samples" / "sequence" / "image_2", frames)
        shutil.copy(ROOT / "samples" / "sequence" / "times.txt", frames / "times.txt")
        proc = subprocess.run([str(Path(sys.executable).parent / "undemon-infer"), "odometry", str(frames),
                               "--out", str(Path(tmp) / "out")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "training camera" in proc.stderr + proc.stdout  # the server's camera for frames without intrinsics
    return re.search(r"^odometry: \d+ frames, .*?path length ([0-9.]+) m;", proc.stderr + proc.stdout, re.M).group(1)


def _here(text: str, server: ServerProcess) -> str:
    return text.replace("127.0.0.1:8000", f"{server.host}:{server.port}").replace("samples/", f"{ROOT}/samples/")


def test_readme_curl_calls(server: ServerProcess, tmp_path: Path) -> None:
    if shutil.which("curl") is None:
        pytest.skip("no curl")
    block = re.search(r"```bash\n(# depth as float32.*?)```", _section(), re.S).group(1)
    commands = [c for c in block.replace("\\\n", " ").splitlines() if c.startswith("curl") and "drive.mp4" not in c]
    assert len(commands) >= 6
    outputs = [subprocess.run(["bash", "-c", "set -o pipefail; " + _here(c, server) + " -f"], cwd=tmp_path,
                              capture_output=True, text=True, timeout=120) for c in commands]
    for c, proc in zip(commands, outputs):
        assert proc.returncode == 0, (c, proc.stderr)
    assert np.load(tmp_path / "street_depth.npy").shape == (375, 1242)
    assert (tmp_path / "street_depth.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "street_disp.jpg").read_bytes()[:3] == b"\xff\xd8\xff"
    assert json.loads(outputs[3].stdout)["camera"]["fx"] == 721.54
    assert f"{json.loads(outputs[4].stdout)['path_length_m']:.2f}" == _cli_path_length()  # as undemon-infer odometry
    assert "undemon_requests_total" in outputs[-1].stdout


def test_readme_websocket_snippet(server: ServerProcess) -> None:
    snippet = re.search(r"```python\n(.*?)```", _section(), re.S).group(1)
    proc = subprocess.run([sys.executable, "-c", _here(snippet, server)], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 21 and lines[0] == "[0.0, 0.0, 0.0]"
    assert f"{float(lines[-1]):.2f}" == _cli_path_length()
