"""`undemon-infer odometry` on a ROS 2 bag: the poses of the same frames as a folder of image files
(same model, same method), the TUM timestamps the header stamps to the nanosecond, --frame-step,
the run's MCAP (--mcap, --depth, --points) read back with mcap + mcap-ros2-support, and one line
for each bad bag or option (exit 2, no output)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from cli_checks import one_line_error, run
from ros_bags import (
    CAMERA,
    STAMP0_NS,
    STEP_NS,
    TOPIC,
    bag_file,
    pose_matrix,
    read_by_topic,
    reference_file,
    sample_frames,
    write_bag,
)
from undemon.atomic import is_temp_file
from undemon.camera import Camera
from undemon.cli.infer import main
from undemon.formats import read_kitti_poses
from undemon.runtime.pointcloud import depth_to_points

FAST = ("--backend", "onnxruntime", "--precision", "fp32", "--threads", "1")
FRAMES = 5


@pytest.fixture(scope="module")
def frames() -> list[np.ndarray]:
    return sample_frames(FRAMES)


@pytest.fixture(scope="module")
def folder(frames: list, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The bag's frames as PNG files."""
    root = tmp_path_factory.mktemp("files")
    for i, rgb in enumerate(frames):
        reference_file(root, i, rgb, "rgb8")
    return root


def _flags() -> list[object]:
    fx, fy, cx, cy = CAMERA  # the bag's recorded camera, given to the folder's run
    return ["--fx", fx, "--fy", fy, "--cx", cx, "--cy", cy]


@pytest.mark.parametrize(("method", "storage"), [("network", "sqlite3"), ("auto", "mcap")])
def test_a_bag_gives_the_poses_of_its_frames_as_files(tmp_path: Path, frames: list, folder: Path,
                                                      tiny_model_dir: Path, method: str, storage: str) -> None:
    bag = write_bag(tmp_path / "rec", frames, "rgb8", storage)
    common = ["--model", tiny_model_dir, "--method", method, *FAST]
    res = run(main, "odometry", folder, "--out", tmp_path / "a", *common, *_flags())
    assert res.exit_code == 0, res.output
    res = run(main, "odometry", bag, "--topic", TOPIC, "--out", tmp_path / "b", *common)
    assert res.exit_code == 0, res.output
    assert f"timestamps: the bag's header stamps ({TOPIC})" in res.output
    assert f"odometry: {FRAMES} frames" in res.output
    assert (tmp_path / "a" / "poses_kitti.txt").read_bytes() == (tmp_path / "b" / "poses_kitti.txt").read_bytes()
    stamps = [line.split()[0] for line in (tmp_path / "b" / "poses_tum.txt").read_text().splitlines()]
    assert stamps == [f"{(STAMP0_NS + i * STEP_NS) // 10**9}.{(STAMP0_NS + i * STEP_NS) % 10**9:09d}"
                      for i in range(FRAMES)]
    tum_a = [line.split()[1:] for line in (tmp_path / "a" / "poses_tum.txt").read_text().splitlines()]
    tum_b = [line.split()[1:] for line in (tmp_path / "b" / "poses_tum.txt").read_text().splitlines()]
    assert tum_a == tum_b


def test_frame_step_keeps_every_nth_frame(tmp_path: Path, frames: list, folder: Path, tiny_model_dir: Path) -> None:
    bag = bag_file(write_bag(tmp_path / "rec", frames, "rgb8", "mcap"))
    common = ["--model", tiny_model_dir, "--method", "network", "--frame-step", 2, *FAST]
    res = run(main, "odometry", bag, "--topic", TOPIC, "--out", tmp_path / "b", *common)
    assert res.exit_code == 0, res.output
    assert "odometry: 3 frames" in res.output
    stamps = [int(line.split()[0].replace(".", "")) for line in (tmp_path / "b" / "poses_tum.txt").read_text().split(
        "\n") if line]
    assert stamps == [STAMP0_NS + i * STEP_NS for i in (0, 2, 4)]
    kept = tmp_path / "kept"
    for i in (0, 2, 4):
        (kept / f"f_{i:06d}.png").parent.mkdir(exist_ok=True)
        (kept / f"f_{i:06d}.png").write_bytes((folder / f"f_{i:06d}.png").read_bytes())
    res = run(main, "odometry", kept, "--out", tmp_path / "k", "--model", tiny_model_dir, "--method", "network", *FAST)
    assert res.exit_code == 0, res.output
    np.testing.assert_array_equal(read_kitti_poses(tmp_path / "k" / "poses_kitti.txt"),
                                  read_kitti_poses(tmp_path / "b" / "poses_kitti.txt"))
    res = run(main, "odometry", folder, "--out", tmp_path / "f", "--model", tiny_model_dir, "--method", "network",
              "--frame-step", 2, *FAST)
    assert res.exit_code == 0, res.output
    assert (tmp_path / "f" / "poses_kitti.txt").read_bytes() == (tmp_path / "k" / "poses_kitti.txt").read_bytes()


def test_the_mcap_holds_the_poses_depth_and_points_of_each_frame(tmp_path: Path, frames: list,
                                                                 tiny_model_dir: Path) -> None:
    bag = write_bag(tmp_path / "rec", frames, "rgb8", "mcap")
    out = tmp_path / "run"
    res = run(main, "odometry", bag, "--topic", TOPIC, "--out", out, "--model", tiny_model_dir, "--method", "network",
              "--depth", "--save", "npy", "--mcap", out / "run.mcap", "--points", 4, *FAST)
    assert res.exit_code == 0, res.output
    assert f"MCAP {out / 'run.mcap'}" in res.output
    got = read_by_topic(out / "run.mcap")
    stamps = [STAMP0_NS + i * STEP_NS for i in range(FRAMES)]
    assert {t: {name for name, _, _ in m} for t, m in got.items()} == {
        "/tf": {"tf2_msgs/msg/TFMessage"}, "/undemon/odom": {"nav_msgs/msg/Odometry"},
        "/undemon/path": {"nav_msgs/msg/Path"}, "/undemon/depth/image": {"sensor_msgs/msg/Image"},
        "/undemon/depth/camera_info": {"sensor_msgs/msg/CameraInfo"},
        "/undemon/points": {"sensor_msgs/msg/PointCloud2"}}
    for topic, messages in got.items():
        assert [t for _, t, _ in messages] == stamps, topic
    poses = read_kitti_poses(out / "poses_kitti.txt")
    for i, (_, _, odom) in enumerate(got["/undemon/odom"]):
        assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "cam_left")
        np.testing.assert_allclose(pose_matrix(odom.pose.pose), poses[i], rtol=1e-8, atol=1e-9)
    path = got["/undemon/path"][-1][2]
    assert len(path.poses) == FRAMES
    for i, stamped in enumerate(path.poses):
        np.testing.assert_allclose(pose_matrix(stamped.pose), poses[i], rtol=1e-8, atol=1e-9)
    fx, fy, cx, cy = CAMERA
    for i in range(FRAMES):
        depth = np.load(out / "depth" / f"{i:06d}_depth.npy")
        image, info, cloud = (got[t][i][2] for t in ("/undemon/depth/image", "/undemon/depth/camera_info",
                                                     "/undemon/points"))
        assert bytes(image.data) == depth.astype("<f4").tobytes() and image.header.frame_id == "cam_left"
        assert list(info.k) == [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
        points = np.frombuffer(bytes(cloud.data), [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])
        xyz, rgb = depth_to_points(depth, Camera(fx, fy, cx, cy, 256, 128), frames[i], stride=4)
        assert len(points) == len(xyz) > 0
        np.testing.assert_array_equal(np.stack([points["x"], points["y"], points["z"]], 1), xyz)
        packed = points["rgb"]
        np.testing.assert_array_equal(np.stack([packed >> 16, (packed >> 8) & 255, packed & 255], 1), rgb)


def test_mcap_options_and_a_run_that_stops_leave_no_mcap(tmp_path: Path, frames: list, folder: Path,
                                                         tiny_model_dir: Path) -> None:
    bag = write_bag(tmp_path / "rec", frames[:3], "rgb8")
    common = ["--model", tiny_model_dir, "--method", "network", *FAST]
    one_line_error(run(main, "odometry", folder, "--points", 2, "--out", tmp_path / "o", *common), 2,
                   "--points: give --mcap")
    one_line_error(run(main, "odometry", folder, "--mcap", tmp_path / "o" / "m.bag", "--out", tmp_path / "o",
                       *common), 2, "must end in .mcap")
    one_line_error(run(main, "odometry", bag, "--topic", TOPIC, "--mcap", bag / "m.mcap", "--out", tmp_path / "o",
                       *common), 2, "is (or lies inside) the input")
    one_line_error(run(main, "odometry", folder, "--save", "none", "--depth", "--out", tmp_path / "o", *common), 2,
                   "--save none writes no depth files")
    assert not (tmp_path / "o").exists()
    back = write_bag(tmp_path / "back", frames[:4], stamps_ns=[STAMP0_NS + i * STEP_NS for i in (0, 1, 2, 1)])
    res = run(main, "odometry", back, "--topic", TOPIC, "--out", tmp_path / "b", "--mcap", tmp_path / "m" / "m.mcap",
              *common)
    one_line_error(res, 2, "back_000003: stamp")
    assert not (tmp_path / "m").exists()  # no MCAP of a run that did not complete, nor its folder
    assert not [p for p in tmp_path.rglob("*") if is_temp_file(p)]
    res = run(main, "odometry", folder, "--out", tmp_path / "d", "--depth", "--save", "none", "--mcap",
              tmp_path / "d" / "m.mcap", *common)
    assert res.exit_code == 0, res.output
    assert not (tmp_path / "d" / "depth").exists()
    assert set(read_by_topic(tmp_path / "d" / "m.mcap")) >= {"/undemon/depth/image", "/undemon/odom"}


def _bad(tmp: Path, frames: list) -> dict[str, tuple[list[object], str]]:
    """name -> (arguments, a needle of the error line)."""
    good = bag_file(write_bag(tmp / "good", frames[:3], storage="mcap"))
    data = good.read_bytes()
    (tmp / "truncated.mcap").write_bytes(data[: len(data) // 2])
    (tmp / "empty.db3").write_bytes(b"")
    noimage = write_bag(tmp / "noimage", frames[:3], topic=None)
    bayer = write_bag(tmp / "bayer", frames[:3], raw_encoding="bayer_rggb8")
    back = write_bag(tmp / "back", frames[:3], stamps_ns=[STAMP0_NS, STAMP0_NS - 1, STAMP0_NS])
    short = write_bag(tmp / "short", frames[:2])
    return {
        "truncated": ([tmp / "truncated.mcap", "--topic", TOPIC], "not a readable ROS 2 bag"),
        "empty": ([tmp / "empty.db3", "--topic", TOPIC], "bag file is empty"),
        "no image topic": ([noimage, "--topic", TOPIC], "bag has no image topics"),
        "encoding": ([bayer, "--topic", TOPIC], "image encoding 'bayer_rggb8' is not supported"),
        "stamps": ([back, "--topic", TOPIC], "back_000001: stamp"),
        "wrong topic": ([good, "--topic", "/cam/right/image_raw"], f"the bag's image topics: {TOPIC}"),
        "no topic": ([good], f"Give one with --topic: {TOPIC}"),
        "short": ([short, "--topic", TOPIC], "2 frames: the pose model needs at least 3"),
    }


def test_bad_bags_one_line_each(tmp_path: Path, frames: list, tiny_model_dir: Path) -> None:
    for name, (args, needle) in _bad(tmp_path / "bags", frames).items():
        out = tmp_path / name.replace(" ", "_")
        res = run(main, "odometry", *args, "--out", out, "--model", tiny_model_dir, "--method", "network", *FAST)
        one_line_error(res, 2, needle)
        assert not list(out.glob("poses_*.txt")), (name, list(out.rglob("*")))
    assert not [p for p in tmp_path.rglob("*") if is_temp_file(p)]


def test_topic_without_a_bag_is_one_line(folder: Path, tmp_path: Path) -> None:
    one_line_error(run(main, "odometry", folder, "--topic", TOPIC, "--out", tmp_path / "o"), 2, "is not a ROS 2 bag")
    one_line_error(run(main, "odometry", folder, "--frame-step", 0, "--out", tmp_path / "o"), 2, "--frame-step")
    assert not (tmp_path / "o").exists()


def test_help_documents_bags_the_mcap_and_the_live_view() -> None:
    res = run(main, "odometry", "--help")
    assert res.exit_code == 0
    text = " ".join(res.output.split())
    for needle in ("--topic", "--camera-info-topic", "--frame-step", "--mcap PATH", "--points STRIDE",
                   "nav_msgs/msg/Odometry", "tf2_msgs/msg/TFMessage", "nav_msgs/msg/Path", "the trajectory so far",
                   "--foxglove HOST:PORT", "--foxglove-public", "--foxglove-wait", "a bag's header stamps",
                   'pip install ".[live]"'):
        assert needle in text, needle
