"""Outputs that cannot be written are reported before any work starts, for every command: exit
code 3, one line naming the place, nothing written, no temporary file left.

How an unwritable place is made: the tests run as root, so ``chmod`` does not stop writes and a
read-only bind mount needs privileges the suite does not have. A path *under a regular file*
(``blocker.txt/out``) cannot be created by anyone, root included (ENOTDIR), which is what the
tests use. An existing folder given where an output file is expected is the second case.

"Before any work" is shown by giving each command an input that would fail later (a model or
data folder that does not exist): the output error (exit 3) comes first.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import one_line_error
from cli_checks import run as _run
from undemon.atomic import is_temp_file
from undemon.cli.bench import main as bench_main
from undemon.cli.evaluate import main as eval_main
from undemon.cli.export import main as export_main
from undemon.cli.infer import main as infer_main
from undemon.cli.synth import main as synth_main
from undemon.cli.train import main as train_main
from undemon.formats import write_kitti_poses


def _output_error(res, *needles: str) -> None:
    one_line_error(res, 3, *needles)


@pytest.fixture()
def place(tmp_path: Path) -> dict[str, Path]:
    """Inputs and unwritable places: ``blocked`` lies under a regular file."""
    blocker = tmp_path / "blocker.txt"
    blocker.write_text("a regular file")
    image = tmp_path / "frames" / "000000.png"
    image.parent.mkdir()
    for i in range(3):
        cv2.imwrite(str(image.with_name(f"{i:06d}.png")), np.full((32, 64, 3), 40 * (i + 1), np.uint8))
    gt = tmp_path / "gt.txt"
    write_kitti_poses(gt, np.tile(np.eye(4), (3, 1, 1)))
    folder = tmp_path / "a_folder"
    folder.mkdir()
    return {"root": tmp_path, "blocker": blocker, "blocked": blocker / "out", "image": image, "frames": image.parent,
            "gt": gt, "folder": folder, "nowhere": tmp_path / "no_such_model"}


def _untouched(p: dict[str, Path]) -> None:
    """Nothing was written anywhere in the test folder: only the inputs, no temporary files."""
    names = sorted(str(f.relative_to(p["root"])) for f in p["root"].rglob("*") if f.is_file())
    assert names == ["blocker.txt", "frames/000000.png", "frames/000001.png", "frames/000002.png", "gt.txt"], names
    assert not [f for f in p["root"].rglob("*") if is_temp_file(f)]


def test_infer_depth_and_odometry(place: dict[str, Path], tiny_model_dir: Path) -> None:
    p = place
    _output_error(_run(infer_main, "depth", p["image"], "--out", p["blocked"], "--model", p["nowhere"]),
                  "blocker.txt/out", "blocker.txt is a file, not a folder")
    _output_error(_run(infer_main, "odometry", p["frames"], "--out", p["blocked"], "--model", p["nowhere"]),
                  "blocker.txt/out")
    _output_error(_run(infer_main, "odometry", p["frames"], "--out", p["root"] / "odo", "--model", p["nowhere"],
                       "--map", p["blocked"] / "map.ply"), "blocker.txt/out")
    assert not (p["root"] / "odo").exists()  # the --out check does not create the folder
    _untouched(p)


def test_export_train_synth(place: dict[str, Path], tiny_checkpoint: Path) -> None:
    p = place
    _output_error(_run(export_main, tiny_checkpoint, "--out", p["blocked"]), "blocker.txt/out")
    _output_error(_run(train_main, "--data", p["nowhere"], "--out", p["blocked"], "--device", "cpu"),
                  "blocker.txt/out", "run folder cannot be written")
    _output_error(_run(synth_main, p["blocked"], "--frames", 1, "--sequences", 1), "blocker.txt/out")
    _untouched(p)


def test_eval_and_bench_output_files(place: dict[str, Path]) -> None:
    p = place
    pose = ("pose", "--gt", p["gt"], "--pred", p["gt"])
    _output_error(_run(eval_main, *pose, "--json", p["blocked"] / "m.json"), "blocker.txt is a file")
    _output_error(_run(eval_main, *pose, "--plot", p["blocked"] / "t.png"), "blocker.txt is a file")
    _output_error(_run(eval_main, *pose, "--json", p["folder"]), "a_folder: is a folder")
    _output_error(_run(eval_main, "depth", "--data", p["root"], "--split", p["root"] / "no_split.txt",
                       "--json", p["blocked"] / "d.json"), "blocker.txt is a file")
    _output_error(_run(bench_main, "--model", p["nowhere"], "--quick", "--json", p["blocked"] / "b.json"),
                  "blocker.txt is a file")
    _output_error(_run(bench_main, "--model", p["nowhere"], "--quick", "--work", p["blocked"]), "blocker.txt is a file")
    p["folder"].rmdir()
    _untouched(p)


# ------------------------------------------------------------------------ running out of space


@pytest.fixture()
def small_device(tmp_path: Path):
    """A 64 KiB tmpfs (a real full device: ENOSPC, and numpy's errno-less short write). Mounting
    needs root, which the suite has (see above); elsewhere the test is skipped."""
    import subprocess

    mount = tmp_path / "small"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=True)


def test_a_full_device_is_named_with_the_file(place: dict[str, Path], small_device: Path,
                                              tiny_model_dir: Path) -> None:
    out = small_device / "out"
    res = _run(infer_main, "depth", _large_image(place["folder"]), "--out", out, "--model", tiny_model_dir, "--save",
               "npy")
    line = _output_error_line(res)
    assert f"{out / '000000_depth.npy'}: cannot write: no space left on device" in line, line
    assert "requested and" not in line and not [f for f in small_device.rglob("*") if is_temp_file(f)]


def _output_error_line(res) -> str:
    return one_line_error(res, 3)


def _large_image(folder: Path) -> Path:
    """A 256x512 frame: its float32 depth map (512 KiB) does not fit in 64 KiB."""
    path = folder / "000000.png"
    cv2.imwrite(str(path), np.random.default_rng(0).integers(0, 256, (256, 512, 3), dtype=np.uint8))
    return path


def test_the_file_size_limit_is_named_with_the_file(place: dict[str, Path], tiny_model_dir: Path) -> None:
    """A real process under ``ulimit -f`` (64 KiB): the depth map's write stops short."""
    import resource
    import signal
    import subprocess
    import sys

    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG / a short write instead of the signal
        resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))

    out = place["root"] / "out"
    proc = subprocess.run([sys.executable, "-m", "undemon.cli.infer", "depth", str(_large_image(place["folder"])),
                           "--out",
                           str(out), "--model", str(tiny_model_dir), "--save", "npy"],
                          capture_output=True, text=True, timeout=120, preexec_fn=limit)
    assert proc.returncode == 3, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith(f"error: {out / '000000_depth.npy'}: cannot write: "), proc.stderr
    assert "ulimit -f" in last and "Traceback" not in proc.stderr
