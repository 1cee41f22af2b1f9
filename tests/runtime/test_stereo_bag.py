"""runtime/stereo_bag.py and undemon-train --data BAG: a stereo ROS 2 bag of a synthetic rectified
rig (both storage formats) becomes a plain rig folder with the same frames, camera and baseline,
through the plain folder's checks; pairs by stamp (exact or nearest within a tolerance, the
unpaired reported); converted once; each bad bag one line with nothing half-written."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

pytest.importorskip("rosbags")

from cli_checks import one_line_error, run
from ros_bags import LEFT_TOPIC, RIGHT_TOPIC, STAMP0_NS, STEP_NS, bag_file, write_bag, write_stereo_bag
from undemon.atomic import is_temp_file
from undemon.data.kitti_layout import find_snippets
from undemon.errors import BadInputError
from undemon.formats.stereo_calib import read_stereo_calibration
from undemon.runtime.stereo_bag import MAX_UNPAIRED, bag_rig, pair_by_stamp

W, H = 512, 256
BASELINE = 0.54


@pytest.fixture(scope="module")
def rig(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[np.ndarray], list[np.ndarray], tuple, Path]:
    """(left frames, right frames, (fx, fy, cx, cy), the folder) of undemon-synth --layout plain."""
    from undemon.data.synth import generate

    out = tmp_path_factory.mktemp("plain") / "rig"
    generate(out, layout="plain", sequences=1, frames=3, height=H, width=W, seed=3, photos=False)
    calib = read_stereo_calibration(out / "calib.yaml")
    assert calib.baseline_m == pytest.approx(BASELINE)

    def frames(side: str) -> list[np.ndarray]:
        return [cv2.imread(str(f))[:, :, ::-1].copy() for f in sorted((out / side).glob("*.png"))]

    return frames("left"), frames("right"), (calib.fx, calib.fy, calib.cx, calib.cy), out


def _no_leftovers(folder: Path) -> None:
    assert not [p for p in folder.rglob("*") if is_temp_file(p) or p.name == ".bag_rig-staging"]


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_stereo_bag_is_the_plain_rig_of_its_frames(tmp_path: Path, rig: tuple, storage: str) -> None:
    lefts, rights, camera, folder = rig
    jitter = [0, 3_000_000, -2_000_000]  # the right camera's stamps a few ms off
    bag = write_stereo_bag(tmp_path / "stereo", lefts, rights, camera, BASELINE, storage,
                           right_stamps=[STAMP0_NS + i * STEP_NS + jitter[i] for i in range(3)])
    lines: list[str] = []
    out = bag_rig(bag, LEFT_TOPIC, RIGHT_TOPIC, tmp_path / "run" / "bag_rig", log=lines.append)
    assert lines == [f"frames of {bag}: 3 stereo pairs in {out}"]
    assert sorted(p.name for p in out.iterdir()) == ["calib.yaml", "left", "right", "source.txt"]
    for side, frames in (("left", lefts), ("right", rights)):
        files = sorted((out / side).glob("*.png"))
        assert [f.name for f in files] == ["000000.png", "000001.png", "000002.png"]
        for f, rgb in zip(files, frames):
            np.testing.assert_array_equal(cv2.imread(str(f))[:, :, ::-1], rgb)
    calib = read_stereo_calibration(out / "calib.yaml")
    assert (calib.fx, calib.fy, calib.cx, calib.cy) == pytest.approx(camera)
    assert calib.baseline_m == pytest.approx(BASELINE) and calib.fps == pytest.approx(10.0)
    ours, theirs = find_snippets(out, snippet=3), find_snippets(folder, snippet=3)  # through check_drive
    assert len(ours) == len(theirs) == 1
    assert ours[0].baseline_m == pytest.approx(theirs[0].baseline_m)
    a, b = ours[0].camera, theirs[0].camera
    assert (a.fx, a.fy, a.cx, a.cy, a.width, a.height) == pytest.approx((b.fx, b.fy, b.cx, b.cy, b.width, b.height))
    _no_leftovers(tmp_path)


def test_converted_once_and_again_when_the_source_changes(tmp_path: Path, rig: tuple) -> None:
    lefts, rights, camera, _ = rig
    bag = write_stereo_bag(tmp_path / "stereo", lefts, rights, camera, BASELINE)
    target = tmp_path / "run" / "bag_rig"
    bag_rig(bag, LEFT_TOPIC, RIGHT_TOPIC, target)
    first = (target / "left" / "000000.png").stat().st_mtime_ns
    lines: list[str] = []
    bag_rig(bag, LEFT_TOPIC, RIGHT_TOPIC, target, log=lines.append)
    assert lines == [f"frames of {bag}: {target} (converted before)"]
    assert (target / "left" / "000000.png").stat().st_mtime_ns == first
    bag_rig(bag, LEFT_TOPIC, RIGHT_TOPIC, target, tolerance_ns=0, log=lines.append)  # another tolerance
    assert lines[-1] == f"frames of {bag}: 3 stereo pairs in {target}"
    _no_leftovers(tmp_path)


def test_pairing_by_stamp() -> None:
    left = [0, 100, 200, 300, 400]
    exact = pair_by_stamp(left, left)
    assert exact.pairs == [(i, i) for i in range(5)] and exact.tolerance_ns == 25  # a quarter of the interval
    near = pair_by_stamp(left, [2, 97, 230, 305, 1000])
    assert near.pairs == [(0, 0), (1, 1), (3, 3)] and near.left_unpaired == [2, 4] and near.right_unpaired == [2, 4]
    assert pair_by_stamp(left, [0, 100, 200], tolerance_ns=0).pairs == [(0, 0), (1, 1), (2, 2)]
    assert pair_by_stamp(left, [5], tolerance_ns=0).pairs == []
    crowded = pair_by_stamp([0, 10, 20], [11])  # one right frame: its nearest left frame only
    assert crowded.pairs == [(1, 0)] and crowded.left_unpaired == [0, 2]


def test_a_few_unpaired_frames_are_reported_and_left_out(tmp_path: Path, rig: tuple) -> None:
    lefts, rights, camera, _ = rig
    n = 11
    lefts_n, rights_n = [lefts[i % 3] for i in range(n)], [rights[i % 3] for i in range(n)]
    stamps = [STAMP0_NS + i * STEP_NS for i in range(n)]
    bag = write_stereo_bag(tmp_path / "stereo", lefts_n, rights_n[:-1], camera, BASELINE,
                           left_stamps=stamps, right_stamps=stamps[:5] + stamps[6:])  # right frame 5 dropped
    lines: list[str] = []
    out = bag_rig(bag, LEFT_TOPIC, RIGHT_TOPIC, tmp_path / "rig", log=lines.append)
    assert 1 / n <= MAX_UNPAIRED
    assert lines[0] == (f"note: {bag}: 11 frames on {LEFT_TOPIC}, 10 frames on {RIGHT_TOPIC}: 10 pairs by stamp "
                        "(within 25 ms); 1 left and 0 right frames without a partner are left out")
    assert len(list((out / "left").glob("*.png"))) == len(list((out / "right").glob("*.png"))) == 10


def _bad_bags(tmp: Path, rig: tuple) -> dict[str, tuple[Path, str]]:
    """name -> (bag, a needle of the error line)."""
    lefts, rights, camera, _ = rig
    good = bag_file(write_stereo_bag(tmp / "good", lefts, rights, camera, BASELINE, "mcap"))
    data = good.read_bytes()
    (tmp / "truncated.mcap").write_bytes(data[: len(data) // 2])
    (tmp / "empty.db3").write_bytes(b"")
    stamps = [STAMP0_NS + i * STEP_NS for i in range(3)]
    return {
        "truncated": (tmp / "truncated.mcap", "not a readable ROS 2 bag"),
        "empty": (tmp / "empty.db3", "bag file is empty"),
        "no image topic": (write_bag(tmp / "noimage", lefts[:1], topic=None), "bag has no image topics"),
        "encoding": (write_stereo_bag(tmp / "bayer", lefts, rights, camera, BASELINE, raw_encoding="bayer_rggb8"),
                     "image encoding 'bayer_rggb8' is not supported"),
        "stamps": (write_stereo_bag(tmp / "back", lefts, rights, camera, BASELINE,
                                    left_stamps=[stamps[0], stamps[2], stamps[1]]), "back_000002: stamp"),
        "counts": (write_stereo_bag(tmp / "counts", lefts, rights[:1], camera, BASELINE),
                   f"3 frames on {LEFT_TOPIC}, 1 frame on {RIGHT_TOPIC}: 1 pair by stamp"),
        "no right camera": (write_stereo_bag(tmp / "noinfo", lefts, rights, camera, BASELINE, right_info=False),
                            "no sensor_msgs/msg/CameraInfo on /stereo/right/camera_info"),
        "millimetres": (write_stereo_bag(tmp / "mm", lefts, rights, camera, BASELINE * 1000),
                        "looks like millimetres"),
        "swapped": (write_stereo_bag(tmp / "swapped", lefts, rights, camera, -BASELINE), "is not positive"),
    }


def test_bad_bags_one_line_each_and_nothing_half_written(tmp_path: Path, rig: tuple) -> None:
    from undemon.cli.train import main

    for name, (bag, needle) in _bad_bags(tmp_path / "bags", rig).items():
        out = tmp_path / name.replace(" ", "_")
        res = run(main, "--data", bag, "--left-topic", LEFT_TOPIC, "--right-topic", RIGHT_TOPIC, "--out", out)
        error = one_line_error(res, 2, needle)
        assert str(bag) in error, (name, error)
        assert not (out / "bag_rig").exists(), (name, list(out.rglob("*")))
        _no_leftovers(tmp_path)


def test_topics_and_options(tmp_path: Path, rig: tuple) -> None:
    from undemon.cli.train import main

    lefts, rights, camera, folder = rig
    bag = write_stereo_bag(tmp_path / "stereo", lefts, rights, camera, BASELINE)
    one_line_error(run(main, "--data", bag, "--out", tmp_path / "o"), 2,
                   "give --left-topic and --right-topic", f"{LEFT_TOPIC}, {RIGHT_TOPIC}")
    one_line_error(run(main, "--data", bag, "--left-topic", "/nope", "--right-topic", RIGHT_TOPIC, "--out",
                       tmp_path / "o"), 2, "no topic /nope", LEFT_TOPIC)
    one_line_error(run(main, "--data", bag, "--left-topic", LEFT_TOPIC, "--right-topic", LEFT_TOPIC, "--out",
                       tmp_path / "o"), 2, "are both")
    one_line_error(run(main, "--data", folder, "--left-topic", LEFT_TOPIC, "--out", tmp_path / "o"), 2,
                   "is not a ROS 2 bag")
    assert not (tmp_path / "o").exists()
    with pytest.raises(BadInputError, match="give a larger --pair-tolerance"):
        bag_rig(write_stereo_bag(tmp_path / "apart", lefts, rights, camera, BASELINE,
                                 right_stamps=[STAMP0_NS + i * STEP_NS + 40_000_000 for i in range(3)]),
                LEFT_TOPIC, RIGHT_TOPIC, tmp_path / "r")


def test_undemon_train_trains_on_a_stereo_bag(tmp_path: Path, rig: tuple) -> None:
    pytest.importorskip("torch")
    from undemon.cli.train import main

    lefts, rights, camera, _ = rig
    bag = bag_file(write_stereo_bag(tmp_path / "stereo", lefts, rights, camera, BASELINE, "mcap"))
    run_dir = tmp_path / "run"
    tiny = ["--height", "128", "--width", "256", "--width-mult", "0.0625", "--batch-size", "1", "--device", "cpu",
            "--precision", "fp32", "--threads", "1", "--checkpoint-every", "1", "--val-every", "1"]
    args = ["--data", bag, "--left-topic", LEFT_TOPIC, "--right-topic", RIGHT_TOPIC, "--out", run_dir, *tiny]
    res = run(main, *args, "--steps", 1)
    assert res.exit_code == 0, res.output
    assert f"frames of {bag}: 3 stereo pairs in {run_dir / 'bag_rig'}" in res.output
    assert (run_dir / "last.pt").is_file()
    res = run(main, *args, "--steps", 2, "--resume")
    assert res.exit_code == 0, res.output
    assert "(converted before)" in res.output
    shutil.rmtree(run_dir)
