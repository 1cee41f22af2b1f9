"""SIGINT and SIGTERM on real ``undemon-infer`` processes mid-run: a clean stop (exit 128 + signal,
``interrupted (SIG...)`` as the last line, no traceback), every file written is complete, no partial
or temporary file is left, and odometry keeps the poses so far in readable files.

(``undemon-train`` after SIGKILL: ``test_faults_training.py``; the depth pipeline's own interrupt
test with KITTI-size frames: ``test_infer_pipeline.py``.)
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from child_signals import default_sigint
from undemon.atomic import is_temp_file
from undemon.formats import read_kitti_poses, read_tum

H, W = 128, 256
N = 400  # far more frames than a run gets through before the signal
SUFFIXES = ("_depth.npy", "_disp.jpg")  # the default --save
SIGNALS = pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])


@pytest.fixture(scope="module")
def frames(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``N`` frames (four textures under many names: cheap to make)."""
    root = tmp_path_factory.mktemp("frames")
    rng = np.random.default_rng(0)
    data = [cv2.imencode(".png", cv2.resize(rng.integers(0, 256, (H // 8, W // 8, 3), dtype=np.uint8), (W, H)))[1]
            .tobytes() for _ in range(4)]
    for i in range(N):
        (root / f"{i:06d}.png").write_bytes(data[i % 4])
    return root


def _interrupt(args: list[str], ready, signum: int) -> tuple[int, str]:
    """Start ``undemon-infer ARGS``, wait until ``ready()``, send ``signum``; (exit code, stderr)."""
    proc = subprocess.Popen([sys.executable, "-m", "undemon.cli.infer", *args, "--threads", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)
    try:
        deadline = time.monotonic() + 90
        while not ready() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()[1]  # still running when the signal goes out
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    return proc.returncode, stderr


def _complete_depth_sets(out: Path) -> list[str]:
    """Stems with outputs; asserts each has all three files and that every file parses."""
    assert not [p.name for p in out.rglob("*") if is_temp_file(p)], "temporary files left"
    stems = sorted({p.name[:6] for p in out.glob("*_*") if p.suffix in (".npy", ".png")})
    for stem in stems:
        assert all((out / f"{stem}{s}").is_file() for s in SUFFIXES), f"{stem}: only some outputs"
        assert np.load(out / f"{stem}_depth.npy").shape == (H, W)
        assert cv2.imread(str(out / f"{stem}_disp.jpg")).shape == (H, W, 3)
    return stems


def _clean_stop(code: int, stderr: str, signum: int) -> None:
    assert code == 128 + signum, stderr
    assert stderr.rstrip().splitlines()[-1] == f"interrupted ({signal.Signals(signum).name})", stderr
    assert "Traceback" not in stderr


@SIGNALS
def test_depth_over_a_folder(frames: Path, tiny_model_dir: Path, tmp_path: Path, signum: int) -> None:
    out = tmp_path / "out"
    code, stderr = _interrupt(["depth", str(frames), "--out", str(out), "--model", str(tiny_model_dir)],
                              lambda: len(list(out.glob("*_disp.jpg"))) >= 3, signum)
    _clean_stop(code, stderr, signum)
    stems = _complete_depth_sets(out)
    assert 3 <= len(stems) < N
    assert stems == [f"{i:06d}" for i in range(len(stems))]  # in order, no gaps


@SIGNALS
def test_odometry_keeps_the_poses_so_far(frames: Path, tiny_model_dir: Path, tmp_path: Path, signum: int) -> None:
    out = tmp_path / "out"
    partial = out / "poses_kitti.txt.partial"

    def ready() -> bool:
        return partial.is_file() and partial.read_text().count("\n") >= 3

    code, stderr = _interrupt(["odometry", str(frames), "--out", str(out), "--model", str(tiny_model_dir), "--depth",
                               "--method", "network"], ready, signum)  # a pose per frame, in step with the depth
    _clean_stop(code, stderr, signum)
    # the poses so far keep the .partial names: nothing under the final names looks complete
    assert not (out / "poses_kitti.txt").exists() and not (out / "poses_tum.txt").exists()
    poses = read_kitti_poses(partial)
    stamps, tum = read_tum(out / "poses_tum.txt.partial")
    assert f"stopped early: the poses of the first {len(poses)} frames are in {partial}" in stderr
    assert 3 <= len(poses) < N and len(stamps) == len(poses)
    assert np.isfinite(poses).all() and np.allclose(poses[0], np.eye(4))
    np.testing.assert_allclose(stamps, np.arange(len(poses)) / 10.0)
    np.testing.assert_allclose(tum[:, :3, 3], poses[:, :3, 3], atol=1e-6)  # the two files agree
    stems = _complete_depth_sets(out / "depth")  # depth files still queued at the signal are dropped, not cut
    assert stems == [f"{i:06d}" for i in range(len(stems))] and len(stems) <= len(poses) + 1


def test_run_cli_turns_sigterm_into_a_clean_stop_and_restores_the_handler(tmp_path: Path) -> None:
    import os

    import click
    from click.testing import CliRunner

    from undemon.atomic import atomic_open
    from undemon.cli.common import run_cli

    @click.command()
    @run_cli
    def cmd() -> None:
        with atomic_open(tmp_path / "result.txt") as handle:
            handle.write("half")
            os.kill(os.getpid(), signal.SIGTERM)  # arrives mid-write
            handle.write(" and the rest")

    before = signal.getsignal(signal.SIGTERM)
    res = CliRunner().invoke(cmd, [])
    assert res.exit_code == 143 and res.output.strip() == "interrupted (SIGTERM)"
    assert list(tmp_path.iterdir()) == []  # the partial file was removed, not left behind
    assert signal.getsignal(signal.SIGTERM) is before


def test_run_cli_reports_a_bug_in_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    import click
    from click.testing import CliRunner

    from undemon.cli.common import run_cli

    @click.command()
    @run_cli
    def cmd() -> None:
        {}["missing"]  # a bug

    res = CliRunner().invoke(cmd, [])
    assert res.exit_code == 1 and len(res.output.strip().splitlines()) == 1
    assert res.output.startswith("error: internal error (KeyError: 'missing'); rerun with UNDEMON_TRACEBACK=1")
    monkeypatch.setenv("UNDEMON_TRACEBACK", "1")
    assert isinstance(CliRunner().invoke(cmd, []).exception, KeyError)  # the traceback when asked for
