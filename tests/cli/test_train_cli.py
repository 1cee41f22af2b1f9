"""`undemon-train` as a user runs it: a short run writes checkpoints; a bad data folder is one line, exit 2."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from undemon.cli.train import main
from undemon.data.synth import generate
from undemon.train.checkpoint import load_checkpoint

TINY = ["--height", "128", "--width", "256", "--width-mult", "0.0625", "--batch-size", "1", "--device", "cpu",
        "--checkpoint-every", "2", "--val-every", "2"]


def test_short_run_then_resume(tmp_path: Path) -> None:
    data = tmp_path / "synth"
    generate(data, layout="odometry", sequences=1, frames=5, height=128, width=256, seed=5)
    run = tmp_path / "run"
    result = CliRunner().invoke(main, ["--data", str(data), "--out", str(run), "--steps", "4", "--stop-at", "2", *TINY])
    assert result.exit_code == 0, result.output
    assert load_checkpoint(run / "last.pt")["step"] == 2
    result = CliRunner().invoke(main, ["--data", str(data), "--out", str(run), "--steps", "4", "--resume", *TINY])
    assert result.exit_code == 0, result.output
    assert load_checkpoint(run / "last.pt")["step"] == 4
    assert sorted(p.name for p in run.glob("*.pt")) == ["last.pt", "step_0000002.pt", "step_0000004.pt"]


def test_not_a_kitti_folder(tmp_path: Path) -> None:
    (tmp_path / "holiday_photos").mkdir()
    result = CliRunner().invoke(main, ["--data", str(tmp_path / "holiday_photos"), "--out", str(tmp_path / "r"),
                                       "--steps", "2", *TINY])
    assert result.exit_code == 2
    assert "not a KITTI layout" in result.output and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_resume_without_checkpoint(tmp_path: Path) -> None:
    data = tmp_path / "synth"
    generate(data, layout="odometry", sequences=1, frames=4, height=128, width=256, seed=6)
    result = CliRunner().invoke(main, ["--data", str(data), "--out", str(tmp_path / "empty"), "--resume", *TINY])
    assert result.exit_code == 2 and "nothing to resume" in result.output
