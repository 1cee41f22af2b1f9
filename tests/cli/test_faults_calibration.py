"""Bad calibration and other side files: KITTI calib files with missing keys, unparseable or
non-finite numbers, intrinsics that do not fit the image (cx outside, fx <= 0, a baseline the
wrong way), bad --fx/--cx flags; timestamps, ground-truth / predicted poses, training configs,
split lists and saved predictions. Each: a one-line error naming the file, exit code 2, and no
output written (the checks run before any work).
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import one_line_error as _one_line_error
from cli_checks import run as _run
from undemon.cli.evaluate import main as eval_main
from undemon.cli.infer import main as infer_main
from undemon.cli.train import main as train_main
from undemon.formats import write_kitti_poses

H, W = 64, 128
FX = 100.0


def _outputs(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if p.is_file()) if folder.exists() else []


def _projections(fx: float = FX, cx: float = W / 2, baseline: float = 0.5) -> list[np.ndarray]:
    P2 = np.array([[fx, 0, cx, 0], [0, fx, H / 2, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -fx * baseline
    return [P2, P2, P2, P3]


def _calib_text(**kw: float) -> str:
    keys = ("P0", "P1", "P2", "P3")
    lines = [f"{k}: " + " ".join(f"{v:.6e}" for v in P.ravel()) for k, P in zip(keys, _projections(**kw))]
    return "\n".join(lines + ["Tr: " + " ".join(["1 0 0 0 0 1 0 0 0 0 1 0"])]) + "\n"


def _sequence(root: Path, calib: str | None, frames: int = 4) -> Path:
    """A KITTI odometry sequence folder root/image_2/%06d.png with ``calib`` as root/calib.txt."""
    (root / "image_2").mkdir(parents=True)
    rng = np.random.default_rng(0)
    for i in range(frames):
        cv2.imwrite(str(root / "image_2" / f"{i:06d}.png"), rng.integers(0, 256, (H, W, 3), dtype=np.uint8))
    if calib is not None:
        (root / "calib.txt").write_text(calib)
    return root


GOOD = _calib_text()
CALIBRATIONS = {
    "missing keys": ("P0: 1 2 3 4 5 6 7 8 9 10 11 12\n", "missing P2, P3"),
    "unparseable": (GOOD.replace(GOOD.splitlines()[2].split()[1], "abc", 1), "not a number: 'abc'"),
    "non-finite": (GOOD.replace(GOOD.splitlines()[2].split()[3], "nan", 1), "non-finite number"),
    "wrong count": (GOOD.replace(GOOD.splitlines()[2], GOOD.splitlines()[2].rsplit(" ", 1)[0]),
                    "P2 has 11 numbers, expected 12"),
    "not key: value": (GOOD + "this line has no colon\n", "expected 'key: numbers'"),
    "binary": (None, "cannot read calibration file"),
    "fx <= 0": (_calib_text(fx=-5.0), "focal length is not positive"),
    "cx outside": (_calib_text(cx=5 * W), "lies outside the 128x64 image"),
    "baseline wrong way": (_calib_text(baseline=-0.5), "camera 3 is not to the right of camera 2"),
}


@pytest.mark.parametrize("case", list(CALIBRATIONS))
def test_bad_odometry_calibration(case: str, tiny_model_dir: Path, tmp_path: Path) -> None:
    text, message = CALIBRATIONS[case]  # text None: not UTF-8
    seq = _sequence(tmp_path / "seq", None)
    calib = seq / "calib.txt"
    if text is None:
        calib.write_bytes(b"P2: \xff\xfe\x00 not utf-8")
    else:
        calib.write_text(text)
    out = tmp_path / "out"
    res = _run(infer_main, "depth", seq / "image_2" / "000000.png", "--out", out, "--model", tiny_model_dir)
    _one_line_error(res, 2, "calib.txt", message)
    for depth in ([], ["--depth"]):  # the pose network takes no intrinsics, yet a broken file is refused
        res = _run(infer_main, "odometry", seq, "--out", out, "--model", tiny_model_dir, *depth)
        _one_line_error(res, 2, str(calib), message)
        assert _outputs(out) == []  # checked before any output (no poses, no depth files)


def test_good_calibration_is_used(tiny_model_dir: Path, tmp_path: Path) -> None:
    """The control: the same files with a valid calib.txt run and say so."""
    seq = _sequence(tmp_path / "seq", GOOD)
    res = _run(infer_main, "odometry", seq, "--out", tmp_path / "out", "--model", tiny_model_dir, "--depth")
    assert res.exit_code == 0, res.output
    assert "camera: calibration file" in res.output and f"fx={FX:.2f}" in res.output


def test_bad_raw_calibration(tiny_model_dir: Path, tmp_path: Path) -> None:
    drive = tmp_path / "2011_09_26" / "2011_09_26_drive_0001_sync" / "image_02" / "data"
    drive.mkdir(parents=True)
    cv2.imwrite(str(drive / "0000000000.png"), np.full((H, W, 3), 90, np.uint8))
    calib = tmp_path / "2011_09_26" / "calib_cam_to_cam.txt"
    calib.write_text("P_rect_02: " + " ".join(["1"] * 12) + "\n")
    res = _run(infer_main, "depth", drive / "0000000000.png", "--out", tmp_path / "out", "--model", tiny_model_dir)
    _one_line_error(res, 2, "calib_cam_to_cam.txt", "missing P_rect_03")


@pytest.mark.parametrize("flags, message", [
    (["--fx", "0"], "--fx must be > 0 pixels (got 0.0)"),
    (["--fx", "-300"], "--fx must be > 0 pixels (got -300.0)"),
    (["--fx", "nan"], "--fx must be a finite number of pixels (got nan)"),
    (["--fx", "300", "--fy", "inf"], "--fy must be a finite number of pixels (got inf)"),
    (["--fx", "700", "--cy", "nan"], "--cy must be a finite number of pixels (got nan)"),
    (["--fx", "700", "--cx", "-inf"], "--cx must be a finite number of pixels (got -inf)"),
    (["--fx", "300", "--fy", "-2"], "--fy must be > 0 pixels (got -2.0)"),
    (["--fx", "300", "--cx", "1000"], "principal point (1000.0, 31.5) lies outside the 128x64 image"),
    (["--fx", "300", "--cy", "-1"], "lies outside the 128x64 image"),
    (["--cx", "10"], "--fy/--cx/--cy need --fx"),
])
def test_bad_intrinsics_flags(flags: list[str], message: str, tiny_model_dir: Path, tmp_path: Path) -> None:
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.full((H, W, 3), 90, np.uint8))
    out = tmp_path / "out"
    _one_line_error(_run(infer_main, "depth", image, "--out", out, "--model", tiny_model_dir, *flags), 2, message)
    assert not out.exists()  # no empty output folder


def test_a_principal_point_outside_is_one_line_naming_the_image_even_with_skip_bad(tiny_model_dir: Path,
                                                                                  tmp_path: Path) -> None:
    """--cx outside the images is the flags' fault, not a file's: --skip-bad does not skip every
    image with a line each; one error line names the first image, and nothing is written."""
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(3):
        cv2.imwrite(str(folder / f"{i:06d}.png"), np.full((H, W, 3), 90 + i, np.uint8))
    out = tmp_path / "out"
    res = _run(infer_main, "depth", folder, "--out", out, "--model", tiny_model_dir, "--fx", "300", "--cx", "1000",
               "--skip-bad")
    line = _one_line_error(res, 2, f"{folder / '000000.png'}: principal point (1000.0, 31.5) lies outside the "
                                   "128x64 image")
    assert not [ln for ln in res.output.splitlines() if "principal point" in ln and ln != line], res.output
    assert not out.exists()


@pytest.mark.parametrize("flags", [["--fx", "-1"], ["--fx", "700", "--cy", "nan"], ["--cx", "10"]])
def test_odometry_refuses_bad_intrinsics_flags_even_without_depth(flags: list[str], tiny_model_dir: Path,
                                                                   tmp_path: Path) -> None:
    seq = _sequence(tmp_path / "seq", None)
    _one_line_error(_run(infer_main, "odometry", seq, "--out", tmp_path / "out", "--model", tiny_model_dir,
                         *flags), 2, f"--{flags[-2].lstrip('-')}" if flags[0] != "--cx" else "need --fx")
    assert _outputs(tmp_path / "out") == []


def test_odometry_says_that_intrinsics_flags_without_depth_are_not_used(tiny_model_dir: Path,
                                                                         tmp_path: Path) -> None:
    seq = _sequence(tmp_path / "seq", None)
    # the pose network alone reads no camera
    res = _run(infer_main, "odometry", seq, "--out", tmp_path / "out", "--model", tiny_model_dir, "--fx", "100",
               "--method", "network")
    assert res.exit_code == 0, res.output
    assert "note: --fx/--fy/--cx/--cy are used for depth only" in res.output
    res = _run(infer_main, "odometry", seq, "--out", tmp_path / "o2", "--model", tiny_model_dir, "--fx", "100",
               "--method", "network", "--depth")
    assert res.exit_code == 0 and "used for depth only" not in res.output and "fx=100.00" in res.output
    # the geometric motion (the default, auto) lifts the corners with the camera: the flags are used
    res = _run(infer_main, "odometry", seq, "--out", tmp_path / "o3", "--model", tiny_model_dir, "--fx", "100")
    assert res.exit_code == 0 and "used for depth only" not in res.output and "fx=100.00" in res.output


@pytest.mark.parametrize("flags, expect", [
    (["--fx", "1e30"], "1e+30 px gives a"),
    (["--fx", "0.001"], "0.001 px gives a 180 degree horizontal field of view over 128 px"),
    (["--fx", "100", "--fy", "400"], "fy/fx = 4"),
])
def test_implausible_intrinsics_are_warned_about(flags: list[str], expect: str, tiny_model_dir: Path,
                                                 tmp_path: Path) -> None:
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.full((H, W, 3), 90, np.uint8))
    res = _run(infer_main, "depth", image, "--out", tmp_path / "out", "--model", tiny_model_dir, *flags)
    assert res.exit_code == 0, res.output
    warnings = [ln for ln in res.output.splitlines() if ln.startswith("warning: implausible camera")]
    assert len(warnings) == 1 and expect in warnings[0], res.output
    res = _run(infer_main, "depth", image, "--out", tmp_path / "ok", "--model", tiny_model_dir, "--fx", "100")
    assert res.exit_code == 0 and "warning" not in res.output  # a 65 degree field of view: no warning


def test_bad_timestamps_and_ground_truth_for_odometry(tiny_model_dir: Path, tmp_path: Path) -> None:
    seq = _sequence(tmp_path / "seq", GOOD)
    out = tmp_path / "out"
    for text, message in (("0.0\n0.1\n", "2 timestamps for 4 frames"), ("0.0\nsoon\n0.2\n0.3\n", "line 2: not a "
                                                                                                 "timestamp")):
        (seq / "times.txt").write_text(text)
        _one_line_error(_run(infer_main, "odometry", seq, "--out", out, "--model", tiny_model_dir), 2,
                        "times.txt", message)
    (seq / "times.txt").unlink()
    gt = tmp_path / "gt.txt"
    for text, message in (("1 0 0 0 0 1 0 0 0 0 1\n", "11 numbers, expected 12"), ("", "no poses"),
                          ("1 0 0 0 0 1 0 0 0 0 1 x\n", "not a number: 'x'")):
        gt.write_text(text)
        _one_line_error(_run(infer_main, "odometry", seq, "--out", out, "--model", tiny_model_dir, "--gt", gt), 2,
                        "gt.txt", message)
    _one_line_error(_run(infer_main, "odometry", seq, "--out", out, "--model", tiny_model_dir, "--gt",
                         tmp_path / "nope.txt"), 2, "nope.txt")
    assert _outputs(out) == []


def test_bad_pose_files_for_eval(tmp_path: Path) -> None:
    gt = tmp_path / "gt.txt"
    poses = np.tile(np.eye(4), (6, 1, 1))
    poses[:, 2, 3] = np.arange(6.0)
    write_kitti_poses(gt, poses)
    lines = gt.read_text().splitlines()
    bad = {
        "missing.txt": (None, "pose file not found"),
        "empty.txt": ("", "no poses"),
        "short_line.txt": ("\n".join(lines[:2] + [" ".join(lines[2].split()[:7])] + lines[3:]) + "\n",
                           "line 3: 7 numbers, expected 12"),
        "word.txt": ("\n".join(lines[:1] + ["a" + lines[1][1:]] + lines[2:]) + "\n", "line 2: not a number"),
        "nan.txt": ("\n".join(lines[:4] + ["nan" + lines[4][lines[4].index(" "):]] + lines[5:]) + "\n",
                    "line 5: non-finite number"),
        "fewer.txt": ("\n".join(lines[:4]) + "\n", "4 poses, but"),
        "binary.bin": (None, "cannot read KITTI poses file"),
    }
    (tmp_path / "binary.bin").write_bytes(bytes(range(256)))
    for name, (text, message) in bad.items():
        if text is not None:
            (tmp_path / name).write_text(text)
        res = _run(eval_main, "pose", "--gt", gt, "--pred", tmp_path / name, "--json", tmp_path / "o" / "m.json")
        _one_line_error(res, 2, name, message)
    res = _run(eval_main, "pose", "--gt", gt, "--pred", gt, "--gt", gt)
    _one_line_error(res, 2, "2 --gt file(s) but 1 --pred file(s)")
    assert _outputs(tmp_path / "o") == []


class Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch '{self.marker}'",))


def test_bad_split_and_prediction_files_for_eval_depth(tmp_path: Path) -> None:
    data = tmp_path / "data"
    data.mkdir()
    split = tmp_path / "split.txt"
    split.write_text("2000_01_01/2000_01_01_drive_0000_sync 0000000000 l\n")
    marker = tmp_path / "PWNED"
    np.save(tmp_path / "objects.npy", np.array([Payload(marker)], dtype=object), allow_pickle=True)
    np.save(tmp_path / "ok.npy", np.zeros((2, 8, 8), np.float32))
    (tmp_path / "truncated.npy").write_bytes((tmp_path / "ok.npy").read_bytes()[:150])
    (tmp_path / "empty.txt").write_text("")
    cases = [
        (["--split", tmp_path / "missing.txt", "--pred", tmp_path / "ok.npy"], "missing.txt: split file not found"),
        (["--split", tmp_path / "empty.txt", "--pred", tmp_path / "ok.npy"], "empty.txt: split file is empty"),
        (["--split", split, "--pred", tmp_path / "objects.npy"], "objects.npy: cannot read predictions"),
        (["--split", split, "--pred", tmp_path / "truncated.npy"], "truncated.npy: cannot read predictions"),
        (["--split", split, "--pred", tmp_path / "ok.npy"], "ok.npy: 2 predictions, but the split has 1"),
        (["--split", split, "--pred", split], "predictions must be a .npy or .npz file"),
        (["--split", split, "--pred", tmp_path / "ok.npy", "--min-depth", "90"], "need 0 < min < max"),
    ]
    for args, message in cases:
        _one_line_error(_run(eval_main, "depth", "--data", data, *args), 2, message)
    assert not marker.exists()  # the object array was refused, not unpickled
    _one_line_error(_run(eval_main, "depth", "--data", tmp_path / "none", "--split", split), 2,
                    "none: data folder not found")


def test_bad_training_options(tmp_path: Path) -> None:
    (tmp_path / "empty_data").mkdir()
    configs = {"broken.toml": ("steps = [\n", "not a valid TOML file"), "unknown.toml": ("nope = 3\n", "nope"),
               "height.toml": ("height = 100\n", "multiples of 128")}
    for name, (text, message) in configs.items():
        (tmp_path / name).write_text(text)
        res = _run(train_main, "--data", tmp_path / "empty_data", "--out", tmp_path / "run", "--config",
                   tmp_path / name)
        _one_line_error(res, 2, message)
    res = _run(train_main, "--data", tmp_path / "empty_data", "--out", tmp_path / "run", "--config",
               tmp_path / "missing.toml")
    _one_line_error(res, 2, "missing.toml: config file not found")
    res = _run(train_main, "--data", tmp_path / "nowhere", "--out", tmp_path / "run", "--device", "cpu")
    _one_line_error(res, 2, "nowhere: data folder not found")
    res = _run(train_main, "--data", tmp_path / "empty_data", "--out", tmp_path / "run", "--device", "cpu")
    _one_line_error(res, 2, "empty_data: not a KITTI layout")
    assert _outputs(tmp_path / "run") == []
