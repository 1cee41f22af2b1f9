"""`undemon-train` under faults, on a tiny synthetic KITTI raw dataset: a truncated image in the
data, a diverging run (lr = 1e9, and a NaN loss injected) that must stop with exit code 4 and keep
the last good checkpoint, and a real process killed with SIGKILL after its first checkpoint that
``--resume`` (run in-process: torch is already imported here) continues from that checkpoint.
"""

from __future__ import annotations

import hashlib
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from click.testing import CliRunner

from undemon.atomic import is_temp_file
from undemon.cli.train import main as train_main
from undemon.train.checkpoint import load_checkpoint

#: the cheapest run that exercises the loop: 128x128, stereo loss only, 1/16 width, one image per step
TINY = ["--batch-size", "1", "--width-mult", "0.0625", "--height", "128", "--width", "128", "--device", "cpu",
        "--val-every", "1000", "--stereo-only"]


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One synthetic drive of 4 frames at 128x256 (2 training snippets)."""
    from undemon.data.synth import generate

    root = tmp_path_factory.mktemp("train_data")
    generate(root, layout="raw", sequences=1, frames=4, height=128, width=256, seed=5)
    return root


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _finite(state: dict) -> bool:
    return all(torch.isfinite(v).all() for net in ("disp_net", "pose_net") for v in state[net].values()
               if v.is_floating_point())


def test_truncated_training_image_is_named(data: Path, tmp_path: Path) -> None:
    broken = tmp_path / "data"
    shutil.copytree(data, broken)
    image = sorted(broken.rglob("image_02/data/*.png"))[1]
    image.write_bytes(image.read_bytes()[:200])
    res = CliRunner().invoke(train_main, ["--data", str(broken), "--out", str(tmp_path / "run"), "--steps", "2", *TINY])
    assert res.exit_code == 2, res.output
    errors = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and image.name in errors[0] and "truncated PNG" in errors[0], res.output
    assert not list((tmp_path / "run").glob("*.pt"))


def test_huge_learning_rate_stops_with_exit_4_and_keeps_the_good_checkpoint(data: Path, tmp_path: Path) -> None:
    run = tmp_path / "run"
    res = CliRunner().invoke(train_main, ["--data", str(data), "--out", str(run), "--steps", "4", "--lr", "1e9",
                                          "--checkpoint-every", "1", *TINY])
    assert res.exit_code == 4, res.output
    errors = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "training diverged" in errors[0] and "Traceback" not in res.output, res.output
    if (run / "last.pt").exists():  # a checkpoint from before the divergence: finite, and named
        state = load_checkpoint(run / "last.pt")
        assert _finite(state) and f"(step {state['step']}) is kept" in errors[0]
        assert state["step"] < 4
    else:
        assert "no checkpoint was written" in errors[0]
    assert not [p for p in run.iterdir() if is_temp_file(p)]


def test_nan_loss_keeps_the_last_checkpoint_byte_for_byte(data: Path, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    from undemon.train.trainer import Trainer

    real = Trainer._forward_loss
    calls = {"n": 0}

    def forward_loss(self, batch):  # the 2nd step's loss is NaN
        calls["n"] += 1
        total, parts = real(self, batch)
        return (total * float("nan"), parts) if calls["n"] == 2 else (total, parts)

    monkeypatch.setattr(Trainer, "_forward_loss", forward_loss)
    run = tmp_path / "run"
    res = CliRunner().invoke(train_main, ["--data", str(data), "--out", str(run), "--steps", "6",
                                          "--checkpoint-every", "1", *TINY])
    assert res.exit_code == 4, res.output
    assert "training diverged: loss nan at step 2" in res.output
    assert f"{run / 'last.pt'} (step 1) is kept" in res.output
    assert _sha(run / "last.pt") == _sha(run / "step_0000001.pt")  # the step-1 checkpoint, untouched
    state = load_checkpoint(run / "last.pt")
    assert state["step"] == 1 and _finite(state)
    assert sorted(p.name for p in run.glob("*.pt")) == ["last.pt", "step_0000001.pt"]


def test_sigkill_after_the_first_checkpoint_then_resume(data: Path, tmp_path: Path) -> None:
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "undemon.cli.train", "--data", str(data), "--out", str(run), "--steps", "40",
           "--checkpoint-every", "1", *TINY]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (run / "last.pt").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()[1]  # still training when the first checkpoint appeared
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == -signal.SIGKILL
    killed_at = load_checkpoint(run / "last.pt")["step"]  # the rename is atomic: a complete checkpoint
    assert 1 <= killed_at < 40
    resumed = CliRunner().invoke(train_main, [*cmd[3:], "--resume", "--stop-at", str(killed_at + 1)])  # in-process
    assert resumed.exit_code == 0, resumed.output
    assert f"from step {killed_at} to 40" in resumed.output  # same schedule as the killed run
    state = load_checkpoint(run / "last.pt")
    assert state["step"] == killed_at + 1 and state["config"]["steps"] == 40 and _finite(state)
    assert not [p for p in run.iterdir() if is_temp_file(p)]
