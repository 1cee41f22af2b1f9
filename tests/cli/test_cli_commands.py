"""What every command shares: --version, `python -m undemon`, the train extra named when torch is
missing, progress that reads well with and without a terminal, and explicit options over --quick."""

from __future__ import annotations

import json
import os
import pty
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import run
from torch_blocker import BLOCK_TORCH
from undemon import __version__

COMMANDS = {"undemon-infer": "infer", "undemon-export": "export", "undemon-train": "train",
            "undemon-eval": "evaluate", "undemon-bench": "bench", "undemon-synth": "synth"}


@pytest.mark.parametrize("name, module", sorted(COMMANDS.items()))
def test_version_on_every_command(name: str, module: str) -> None:
    import importlib

    main = importlib.import_module(f"undemon.cli.{module}").main
    res = run(main, "--version")
    assert res.exit_code == 0, res.output
    assert res.output.strip().endswith(__version__)


def test_python_m_undemon_lists_the_commands_without_torch() -> None:
    code = BLOCK_TORCH + "import runpy\nrunpy.run_module('undemon', run_name='__main__')\n"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for name in COMMANDS:
        line = next(ln for ln in proc.stdout.splitlines() if ln.strip().startswith(name))
        assert len(line.split()) > 2, line  # the name and what it does
    proc = subprocess.run([sys.executable, "-m", "undemon", "--version"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == f"undemon {__version__}"


@pytest.mark.parametrize("name, args", [("undemon-train", ["--data", "d", "--out", "o"]),
                                        ("undemon-export", ["last.pt", "--out", "o"])])
def test_train_and_export_without_torch_name_the_extra(name: str, args: list[str], tmp_path: Path) -> None:
    module = COMMANDS[name]
    code = BLOCK_TORCH + f"from undemon.cli.{module} import main\nsys.argv[0] = {name!r}\nmain()\n"
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120,
                          cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {name} needs torch"), proc.stderr
    assert 'pip install ".[train]" in the undemon checkout' in lines[0] and "internal error" not in lines[0]


def test_a_missing_runtime_dependency_is_named_not_reported_as_a_bug(tmp_path: Path) -> None:
    """Without OpenCV (a dependency of every install) the command says which package to install."""
    code = ("import sys\nsys.modules['cv2'] = None\nfrom undemon.cli.infer import main\n"
            "sys.argv[0] = 'undemon-infer'\nmain()\n")
    proc = subprocess.run([sys.executable, "-c", code, "depth", "img.png"], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: cv2 cannot be imported"), proc.stderr
    assert "pip install opencv-python-headless" in lines[0] and "internal error" not in lines[0]


def _images(folder: Path, n: int) -> Path:
    folder.mkdir()
    rng = np.random.default_rng(0)
    for i in range(n):
        cv2.imwrite(str(folder / f"{i:06d}.png"), rng.integers(0, 256, (64, 128, 3), dtype=np.uint8))
    return folder


def test_progress_without_a_terminal_counts_instead_of_a_bare_label(tiny_model_dir: Path, tmp_path: Path) -> None:
    from undemon.cli.infer import main

    res = run(main, "depth", _images(tmp_path / "in", 3), "--out", tmp_path / "out", "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    assert "depth" not in lines  # click's progress bar writes just its label when there is no terminal
    assert "depth: 3/3 done" in lines
    assert any(ln.startswith("camera: ") for ln in lines)


def test_camera_line_is_not_glued_to_the_bar_on_a_terminal(tiny_model_dir: Path, tmp_path: Path) -> None:
    images = _images(tmp_path / "in", 3)
    master, slave = pty.openpty()
    try:
        proc = subprocess.run([sys.executable, "-c", "from undemon.cli.infer import main\nmain()", "depth",
                               str(images), "--out", str(tmp_path / "out"), "--model", str(tiny_model_dir)],
                              stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave, timeout=120,
                              env={**os.environ, "COLUMNS": "100"})
        os.close(slave)
        slave = -1
        chunks = []
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
    finally:
        if slave >= 0:
            os.close(slave)
        os.close(master)
    assert proc.returncode == 0
    err = b"".join(chunks).decode()
    assert "0/3" in err  # a bar was drawn
    at = err.index("camera: ")
    before = err[:at]
    # the bar's line is ended or cleared first: "camera:" starts a line of its own
    assert before.endswith(("\n", "\x1b[2K")), repr(err[max(0, at - 40):at + 10])


def test_explicit_runs_win_over_quick(tiny_model_dir: Path, tmp_path: Path) -> None:
    from undemon.cli.bench import main

    out = tmp_path / "b.json"
    res = run(main, "--model", tiny_model_dir, "--quick", "--runs", 5, "--no-end-to-end", "--runtime",
              "onnxruntime-fp32",
              "--threads", 1, "--json", out)
    assert res.exit_code == 0, res.output
    timed = [r for r in json.loads(out.read_text()) if r["runtime"] == "onnxruntime-fp32" and r["p50_ms"] is not None]
    assert timed and all(r["runs"] == 5 for r in timed)  # --quick alone: 3


def test_eval_help_says_how_the_snippet_ate_is_computed() -> None:
    from undemon.cli.evaluate import main

    text = " ".join(run(main, "pose", "--help").output.split())
    assert "computed on the n-frame windows of the chained trajectory" in text
    assert "SfMLearner's form" in text and "ate_snippet_sfm_m" in text
    readme = " ".join((Path(__file__).parents[2] / "README.md").read_text().split())
    assert "computed on the n-frame windows of the *chained* trajectory" in readme and "ate_snippet_sfm_m" in readme
    depth = " ".join(run(main, "depth", "--help").output.split())
    assert "the --out folder of undemon-infer depth" in depth and "STEM_depth.npy" in depth
