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
    result = CliRunner().invoke(main, ["--data", str(data), "--out", str(run), "--steps", "4", "--stop-at", "2",
                                       "--precision", "fp32", "--threads", "1", "--log-every", "1",
                                       "--pose-width-mult", "0.125", "--pose-translation-scale", "0.5",
                                       "--sharpness-augment", "--flip-about", "principal-point", *TINY])
    assert result.exit_code == 0, result.output
    assert "(fp32, 1 threads)" in result.output and "first step" in result.output
    saved = load_checkpoint(run / "last.pt")
    assert saved["step"] == 2 and saved["config"]["precision"] == "fp32"
    assert saved["config"]["pose_width_mult"] == 0.125 and saved["config"]["pose_translation_scale"] == 0.5
    assert saved["config"]["sharpness_augment"] is True and saved["config"]["flip_about"] == "principal-point"
    result = CliRunner().invoke(main, ["--data", str(data), "--out", str(run), "--steps", "4", "--resume", *TINY])
    assert result.exit_code == 0, result.output
    assert load_checkpoint(run / "last.pt")["step"] == 4
    assert sorted(p.name for p in run.glob("*.pt")) == ["last.pt", "step_0000002.pt", "step_0000004.pt"]


def test_resume_keeps_every_saved_option(tmp_path: Path) -> None:
    """--resume without --log-every / --threads keeps the run's own (they fell back to the defaults,
    20 and all cores); an option that cannot change on resume is reported as ignored."""
    data = tmp_path / "synth"
    generate(data, layout="odometry", sequences=1, frames=5, height=128, width=256, seed=5)
    run = tmp_path / "run"
    result = CliRunner().invoke(main, ["--data", str(data), "--out", str(run), "--steps", "3", "--stop-at", "1",
                                       "--precision", "fp32", "--threads", "1", "--log-every", "3", *TINY])
    assert result.exit_code == 0, result.output
    result = CliRunner().invoke(main, ["--data", str(data), "--out", str(run), "--resume", "--lr", "0.5",
                                       "--device", "cpu"])
    assert result.exit_code == 0, result.output
    assert "(fp32, 1 threads)" in result.output and "then every 3" in result.output, result.output
    saved = load_checkpoint(run / "last.pt")["config"]
    assert saved["log_every"] == 3 and saved["threads"] == 1 and saved["lr"] == 1e-4
    assert "note: --resume keeps the run's saved options: --lr 0.5 ignored (saved: 0.0001)" in result.output
    result = CliRunner().invoke(main, ["--data", str(data), "--out", str(run), "--resume", "--steps", "4",
                                       "--log-every", "2", "--device", "cpu"])
    assert result.exit_code == 0 and "then every 2" in result.output  # given again: the new value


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


def test_every_training_option_is_the_config_field_of_its_name() -> None:
    """undemon-train hands its options to TrainConfig by name: each one that is not about the run
    itself (data, output, config file, starting point, stopping, a bag's topics) is a field."""
    import dataclasses

    from undemon.cli.train import main
    from undemon.train.config import TrainConfig

    run = {"data", "out", "config", "snippet", "stereo_only", "time_budget", "stop_at", "init", "resume",
           "left_topic", "right_topic", "pair_tolerance", "version"}
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    options = {p.name for p in main.params} - run
    assert options and options <= fields, options - fields
    assert {"snippet", "use_temporal"} <= fields  # the two the command converts (--snippet, --stereo-only)
