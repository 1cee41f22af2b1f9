"""``undemon-synth`` through click's CliRunner, and the shared ``run_cli`` / ``progress`` helpers."""

from __future__ import annotations

from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from undemon.cli.common import progress, run_cli
from undemon.cli.synth import main
from undemon.errors import BadInputError, OutputError
from undemon.formats import read_split


def test_synth_cli_tiny_run(tmp_path: Path) -> None:
    out = tmp_path / "synth"
    result = CliRunner().invoke(main, [str(out), "--sequences", "2", "--frames", "4", "--height", "64",
                                       "--width", "128", "--seed", "5"])
    assert result.exit_code == 0, result.output
    assert "wrote 2 sequences x 4 frames (128x64" in result.output and "frames/s" in result.output
    for k in range(2):
        assert (out / f"2000_01_01/2000_01_01_drive_{k:04d}_sync/image_03/data/0000000003.png").is_file()
        assert (out / f"sequences/{k:02d}/image_2/000003.png").is_file()
    assert [e.folder for e in read_split(out / "splits" / "test_files.txt")] == \
        ["2000_01_01/2000_01_01_drive_0001_sync"] * 4


def test_synth_cli_layout_option(tmp_path: Path) -> None:
    result = CliRunner().invoke(main, [str(tmp_path), "--layout", "odometry", "--sequences", "1", "--frames", "1",
                                       "--height", "32", "--width", "64"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "sequences" / "00" / "calib.txt").is_file() and not (tmp_path / "2000_01_01").exists()
    assert "wrote 1 sequence x 1 frame (64x32" in result.output  # not "1 sequences x 1 frames"


def test_synth_cli_help_has_example() -> None:
    result = CliRunner().invoke(main, ["--help"])
    assert result.exit_code == 0
    assert "Example:" in result.output and "--layout" in result.output and "--seed" in result.output


def test_synth_cli_refuses_file_and_unwritable(tmp_path: Path) -> None:
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    result = CliRunner().invoke(main, [str(a_file), "--frames", "1"])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [f"error: {a_file}: output folder is an existing file"]
    result = CliRunner().invoke(main, [str(a_file / "sub"), "--frames", "1"])
    assert result.exit_code == 3
    assert result.output.startswith("error: ") and "Traceback" not in result.output
    result = CliRunner().invoke(main, [str(tmp_path / "x"), "--layout", "kitti"])
    assert result.exit_code == 2 and "kitti" in result.output


@pytest.mark.parametrize("exc, code, text", [
    (BadInputError("in.png: not an image"), 2, "error: in.png: not an image"),
    (OutputError("out/: not writable"), 3, "error: out/: not writable"),
    (KeyboardInterrupt(), 130, "interrupted"),
    (PermissionError(13, "Permission denied", "/root/x"), 1, "error: Permission denied: /root/x"),
])
def test_run_cli_one_line_errors(exc: BaseException, code: int, text: str) -> None:
    @click.command()
    @run_cli
    def cmd() -> None:
        raise exc

    result = CliRunner().invoke(cmd, [])
    assert result.exit_code == code
    assert result.output.strip() == text


def test_progress_yields_everything_without_tty(capsys) -> None:
    assert list(progress(iter(range(5)), total=5, label="work")) == [0, 1, 2, 3, 4]
    assert list(progress([1, 2], label="no total")) == [1, 2]
    assert "work" in capsys.readouterr().err


def test_synth_cli_interrupted_then_resumed(tmp_path: Path) -> None:
    """SIGINT part way: exit 130 with the hint; --resume then finishes the render byte for byte."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from child_signals import default_sigint
    from tree_digest import tree_digest
    from undemon.data.synth import generate

    options = ["--layout", "raw", "--sequences", "3", "--frames", "12", "--height", "32", "--width", "64",
               "--seed", "5"]
    out = tmp_path / "synth"
    proc = subprocess.Popen([sys.executable, "-c", "from undemon.cli.synth import main; main()", str(out), *options],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"}, preexec_fn=default_sigint)
    first = out / "2000_01_01" / "2000_01_01_drive_0000_sync" / "poses.txt"
    deadline = time.monotonic() + 120
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "--resume" in err and err.strip().splitlines()[-1] == "interrupted (SIGINT)" and "Traceback" not in err
    assert not (out / "synth.json").exists()

    result = CliRunner().invoke(main, [str(out), *options, "--resume"])
    assert result.exit_code == 0, result.output
    assert "kept 1 finished drive of the interrupted render" in result.output

    fresh = tmp_path / "fresh"
    generate(fresh, layout="raw", sequences=3, frames=12, height=32, width=64, seed=5)
    assert tree_digest(out) == tree_digest(fresh)


def test_synth_cli_resume_with_other_options_is_one_line(tmp_path: Path) -> None:
    out = tmp_path / "synth"
    options = ["--layout", "raw", "--sequences", "1", "--frames", "2", "--height", "32", "--width", "64"]
    assert CliRunner().invoke(main, [str(out), *options, "--seed", "1"]).exit_code == 0
    result = CliRunner().invoke(main, [str(out), *options, "--seed", "2", "--resume"])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [
        f"error: {out}: cannot resume: rendered with seed 1 (asked: seed 2); give the same options, "
        f"or render into another folder"]


def test_synth_cli_resume_of_a_complete_render_says_so(tmp_path: Path) -> None:
    """--resume where nothing was interrupted: a larger --sequences extends the complete render
    (the bytes of a fresh render of that many drives), the same count renders nothing, a smaller
    one is refused in one line before any rendering (resuming removes no drive)."""
    from tree_digest import tree_digest
    from undemon.data.synth import generate

    out = tmp_path / "synth"
    options = ["--layout", "raw", "--frames", "2", "--height", "32", "--width", "64", "--textures", "procedural"]
    assert CliRunner().invoke(main, [str(out), *options, "--sequences", "1"]).exit_code == 0
    result = CliRunner().invoke(main, [str(out), *options, "--sequences", "2", "--resume"])
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines()[0] == ("the render was complete (nothing was interrupted): kept 1 drive, "
                                             "rendered 1 more drive")
    assert "interrupted render" not in result.output
    fresh = tmp_path / "fresh"
    generate(fresh, layout="raw", sequences=2, frames=2, height=32, width=64, photos=False)
    assert tree_digest(out) == tree_digest(fresh)
    result = CliRunner().invoke(main, [str(out), *options, "--sequences", "2", "--resume"])
    assert result.exit_code == 0, result.output
    assert result.stdout.splitlines()[0] == "the render was already complete with 2 drives: nothing to render"
    result = CliRunner().invoke(main, [str(out), *options, "--sequences", "1", "--resume"])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [
        f"error: {out}: cannot resume with --sequences 1: the complete render there holds 2 drives, and resuming "
        "removes none; give --sequences 2 or more, or render into another folder"]
    assert tree_digest(out) == tree_digest(fresh)
