"""`undemon-infer depth` on ROS 2 bags with the bundled model: the same depth as from image files
of the same frames, the run's MCAP read back with mcap + mcap-ros2-support, and one line (exit 2,
no traceback, nothing half-written) for each bad bag or option."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from cli_checks import one_line_error, run
from ros_bags import CAMERA, INFO_TOPIC, STAMP0_NS, STEP_NS, TOPIC, bag_file, reference_file, sample_frames, write_bag
from undemon.atomic import is_temp_file
from undemon.cli.infer import main

FAST = ("--backend", "onnxruntime", "--precision", "fp32", "--threads", "1")


@pytest.fixture(scope="module")
def frames() -> list[np.ndarray]:
    return sample_frames(3)


def _messages(path: Path) -> list[tuple[str, int, object]]:
    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        return [(c.topic, m.log_time, d) for _s, c, m, d in reader.iter_decoded_messages()]


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_bag_gives_the_depth_of_its_frames_as_files_and_one_mcap(tmp_path: Path, frames: list, storage: str) -> None:
    bag = bag_file(write_bag(tmp_path / "rec", frames, "mono16", storage))  # the single-file form
    folder = tmp_path / "files"
    for i, rgb in enumerate(frames):
        reference_file(folder, i, rgb, "mono16")
    fx, fy, cx, cy = CAMERA
    res = run(main, "depth", folder, "--out", tmp_path / "a", "--save", "npy", "--fx", fx, "--fy", fy, "--cx", cx,
              "--cy", cy, *FAST)
    assert res.exit_code == 0, res.output
    res = run(main, "depth", bag, "--topic", TOPIC, "--out", tmp_path / "b", "--save", "npy", "--mcap",
              tmp_path / "b" / "depth.mcap", *FAST)
    assert res.exit_code == 0, res.output
    assert f"camera: camera_info {INFO_TOPIC} recorded in {bag} (fx=200.00 fy=198.00" in res.output
    assert "depth: 3 images, mean" in res.output and f"MCAP {tmp_path / 'b' / 'depth.mcap'}" in res.output
    messages = _messages(tmp_path / "b" / "depth.mcap")
    assert [(t, s) for t, s, _ in messages] == [(topic, STAMP0_NS + i * STEP_NS) for i in range(3)
                                                for topic in ("/undemon/depth/image", "/undemon/depth/camera_info")]
    for i in range(3):
        npy = tmp_path / "b" / f"{bag.stem}_{i:06d}_depth.npy"
        assert (tmp_path / "a" / f"f_{i:06d}_depth.npy").read_bytes() == npy.read_bytes()
        image, info = messages[2 * i][2], messages[2 * i + 1][2]
        assert image.header.frame_id == info.header.frame_id == "cam_left"
        depth = np.frombuffer(image.data, "<f4").reshape(image.height, image.width)
        assert depth.tobytes() == np.load(npy).astype("<f4").tobytes()
        assert list(info.k) == [200.0, 0.0, 127.0, 0.0, 198.0, 64.0, 0.0, 0.0, 1.0]


def test_images_into_an_mcap_only(tmp_path: Path, frames: list) -> None:
    png = reference_file(tmp_path / "in", 0, frames[0], "png")
    out = tmp_path / "out"
    res = run(main, "depth", png, "--save", "none", "--mcap", out / "d.mcap", "--out", out, *FAST)
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == ["d.mcap"]
    (image, stamp, depth), (_, _, info) = [(t, s, d) for t, s, d in _messages(out / "d.mcap")]
    assert stamp == 0 and depth.header.frame_id == "camera" and (depth.width, depth.height) == (256, 128)
    assert info.k[0] > 0


def _bad_bags(tmp: Path, frames: list) -> dict[str, tuple[list[str], str]]:
    """name -> (arguments, a needle of the error line)."""
    good = bag_file(write_bag(tmp / "good", frames[:1], storage="mcap"))
    data = good.read_bytes()
    (tmp / "truncated.mcap").write_bytes(data[: len(data) // 2])
    (tmp / "empty.db3").write_bytes(b"")
    noimage = write_bag(tmp / "noimage", frames[:1], topic=None)
    bayer = write_bag(tmp / "bayer", frames[:1], raw_encoding="bayer_rggb8")
    back = write_bag(tmp / "back", frames, stamps_ns=[STAMP0_NS, STAMP0_NS - 1, STAMP0_NS])
    return {
        "truncated": ([str(tmp / "truncated.mcap"), "--topic", TOPIC], "not a readable ROS 2 bag"),
        "empty": ([str(tmp / "empty.db3"), "--topic", TOPIC], "bag file is empty"),
        "no image topic": ([str(noimage), "--topic", TOPIC], "bag has no image topics"),
        "encoding": ([str(bayer), "--topic", TOPIC], "image encoding 'bayer_rggb8' is not supported"),
        "stamps": ([str(back), "--topic", TOPIC], "back_000001: stamp"),
        "wrong topic": ([str(good), "--topic", "/cam/right/image_raw"], f"the bag's image topics: {TOPIC}"),
        "no topic": ([str(good)], f"Give one with --topic: {TOPIC}"),
        "camera info": ([str(good), "--topic", TOPIC, "--camera-info-topic", "/nope"],
                        f"its CameraInfo topics: {INFO_TOPIC}"),
    }


def test_bad_bags_one_line_each_and_nothing_written(tmp_path: Path, frames: list) -> None:
    for name, (args, needle) in _bad_bags(tmp_path / "bags", frames).items():
        out = tmp_path / name.replace(" ", "_")
        res = run(main, "depth", *args, "--out", out, "--save", "none", "--mcap", out / "depth.mcap", *FAST)
        one_line_error(res, 2, needle)
        assert not out.exists(), (name, list(out.rglob("*")))
    assert not [p for p in tmp_path.rglob("*") if is_temp_file(p)]


def test_bad_options(tmp_path: Path, frames: list) -> None:
    bag = write_bag(tmp_path / "rec", frames[:1])
    png = reference_file(tmp_path / "in", 0, frames[0], "png")
    one_line_error(run(main, "depth", png, "--topic", TOPIC), 2, "no input is a ROS 2 bag")
    one_line_error(run(main, "depth", png, "--save", "none"), 2, "--save none writes nothing: give --mcap")
    one_line_error(run(main, "depth", png, "--mcap", tmp_path / "d.bag"), 2, "must end in .mcap")
    inside = bag / "depth.mcap"
    one_line_error(run(main, "depth", bag, "--topic", TOPIC, "--mcap", inside), 2,
                   f"{inside}: is (or lies inside) the input {bag}")
    single = bag_file(write_bag(tmp_path / "one", frames[:1], storage="mcap"))
    one_line_error(run(main, "depth", single, "--topic", TOPIC, "--mcap", single, "--out", tmp_path / "o"), 2,
                   "is (or lies inside) the input")
    assert single.stat().st_size > 0 and not (tmp_path / "o").exists()


def test_without_rosbags_one_line_says_how_to_install_it(tmp_path: Path, frames: list,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    from undemon.runtime import bag as bag_module

    bag = write_bag(tmp_path / "rec", frames[:1])
    bag_module.ros_typestore.cache_clear()
    for name in [m for m in sys.modules if m == "rosbags" or m.startswith("rosbags.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "rosbags", None)
    try:
        one_line_error(run(main, "depth", bag, "--topic", TOPIC), 2, 'pip install ".[ros]"')
        png = reference_file(tmp_path / "in", 0, frames[0], "png")
        one_line_error(run(main, "depth", png, "--mcap", tmp_path / "d.mcap"), 2, 'pip install ".[ros]"')
        assert run(main, "depth", png, "--out", tmp_path / "o", *FAST).exit_code == 0  # images need no rosbags
    finally:
        bag_module.ros_typestore.cache_clear()


def test_help_documents_bags_and_mcap() -> None:
    res = run(main, "depth", "--help")
    assert res.exit_code == 0
    text = " ".join(res.output.split())
    for needle in ("--topic", "--camera-info-topic", "--mcap PATH", "ROS 2 bags", "/undemon/depth/image", "32FC1",
                   "--save none"):
        assert needle in text, needle
