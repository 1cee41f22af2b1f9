"""runtime/mcap_sink.py: the depth of a run as one ROS 2 MCAP file, read back with mcap and
mcap-ros2-support (a reader the project did not write): message types, stamps, sizes, values;
written atomically (nothing left by a run that did not complete)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from ros_bags import STAMP0_NS, STEP_NS, TOPIC, sample_frames, write_bag
from undemon.atomic import is_temp_file
from undemon.camera import Camera
from undemon.runtime.bag import BagFrame, with_bags
from undemon.runtime.depth import DepthResult
from undemon.runtime.mcap_sink import CAMERA_INFO_TOPIC, DEPTH_TOPIC, FRAME_STEP_NS, McapDepthSink
from undemon.runtime.sources import CameraRule, Frame

CAMERA = Camera(200.0, 198.0, 127.0, 64.0, 256, 128, source="test")


def _result(h: int = 128, w: int = 256, seed: int = 0, camera: Camera = CAMERA) -> DepthResult:
    depth = np.random.default_rng(seed).uniform(1.0, 80.0, (h, w)).astype(np.float32)
    depth[: h // 8, : w // 4] = np.nan  # no depth there
    return DepthResult(1.0 / depth, depth, camera, 0.54)


def read_mcap(path: Path) -> dict:
    """What an independent reader finds: the header profile, schemas, channels and decoded messages."""
    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        profile = reader.get_header().profile
        summary = reader.get_summary()
        messages = [(channel.topic, schema.name, message.log_time, decoded)
                    for schema, channel, message, decoded in reader.iter_decoded_messages()]
    schemas = {s.name: s.encoding for s in summary.schemas.values()}
    channels = {c.topic: c.message_encoding for c in summary.channels.values()}
    return {"profile": profile, "schemas": schemas, "channels": channels, "messages": messages,
            "count": summary.statistics.message_count}


def _depth_of(image) -> np.ndarray:
    assert image.encoding == "32FC1" and image.is_bigendian == 0 and image.step == image.width * 4
    return np.frombuffer(image.data, "<f4").reshape(image.height, image.width)


def _no_leftovers(folder: Path) -> None:
    assert not [p for p in folder.rglob("*") if is_temp_file(p)], list(folder.rglob("*"))


def test_every_frame_an_image_and_its_camera_info(tmp_path: Path) -> None:
    path = tmp_path / "out" / "depth.mcap"
    sink = McapDepthSink(path)
    results = [_result(seed=i) for i in range(3)]
    frames = [Frame("a", tmp_path / "a.png", 0, None),  # no time: its position at 10 Hz
              Frame("v_000001", tmp_path / "v.mp4", 1, None, timestamp=12.5, video_frame=True),
              BagFrame("b_000000", tmp_path / "b", 0, None, timestamp=STAMP0_NS / 1e9, video_frame=True,
                       stamp_ns=STAMP0_NS, frame_id="cam_left")]
    for frame, result in zip(frames, results):
        sink.write(frame, result)
    assert not path.exists()  # only when the run completed
    sink.end(None)
    sink.close()
    _no_leftovers(tmp_path)
    got = read_mcap(path)
    assert got["profile"] == "ros2" and got["count"] == 6
    assert got["schemas"] == {"sensor_msgs/msg/Image": "ros2msg", "sensor_msgs/msg/CameraInfo": "ros2msg"}
    assert got["channels"] == {DEPTH_TOPIC: "cdr", CAMERA_INFO_TOPIC: "cdr"}
    stamps = [0 * FRAME_STEP_NS, 12_500_000_000, STAMP0_NS]  # the first frame written: 0 s at 10 Hz
    ids = ["camera", "camera", "cam_left"]
    pairs = [got["messages"][i:i + 2] for i in range(0, 6, 2)]
    for (image, info), result, stamp, frame_id in zip(pairs, results, stamps, ids):
        assert (image[0], image[1], info[0], info[1]) == (DEPTH_TOPIC, "sensor_msgs/msg/Image", CAMERA_INFO_TOPIC,
                                                          "sensor_msgs/msg/CameraInfo")
        for _topic, _type, log_time, msg in (image, info):
            assert log_time == stamp
            assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamp
            assert msg.header.frame_id == frame_id
        depth = _depth_of(image[3])
        assert depth.shape == (128, 256)
        assert depth.tobytes() == result.depth_m.astype("<f4").tobytes()  # NaN where invalid, bit for bit
        assert np.isnan(depth[:16, :64]).all() and np.isfinite(depth[16:]).all()
        cam = info[3]
        assert (cam.width, cam.height, cam.distortion_model) == (256, 128, "plumb_bob")
        assert list(cam.k) == [200.0, 0.0, 127.0, 0.0, 198.0, 64.0, 0.0, 0.0, 1.0]
        assert list(cam.p) == [200.0, 0.0, 127.0, 0.0, 0.0, 198.0, 64.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        assert list(cam.d) == [0.0] * 5 and list(cam.r) == [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]


def test_the_camera_info_is_at_the_depth_image_size(tmp_path: Path) -> None:
    path = tmp_path / "d.mcap"
    sink = McapDepthSink(path)
    sink.write(Frame("a", tmp_path / "a.png", 0, None), _result(64, 128))  # the camera at 256x128: scaled
    sink.end()
    sink.close()
    info = read_mcap(path)["messages"][1][3]
    assert (info.width, info.height) == (128, 64) and info.k[0] == 100.0 and info.k[4] == 99.0


def test_close_without_end_leaves_nothing_and_keeps_an_older_file(tmp_path: Path) -> None:
    path = tmp_path / "out" / "depth.mcap"
    sink = McapDepthSink(path)
    sink.write(Frame("a", tmp_path / "a.png", 0, None), _result())
    assert [p.name for p in (tmp_path / "out").iterdir() if is_temp_file(p)]  # being written beside it
    sink.close()  # an error or Ctrl-C: the run did not complete
    assert not (tmp_path / "out").exists()  # nor the folder made for it
    (tmp_path / "out").mkdir()
    path.write_bytes(b"an older file")
    sink = McapDepthSink(path)
    sink.write(Frame("a", tmp_path / "a.png", 0, None), _result())
    sink.close()
    assert path.read_bytes() == b"an older file"
    _no_leftovers(tmp_path)
    sink = McapDepthSink(path)
    sink.write(Frame("a", tmp_path / "a.png", 0, None), _result())
    sink.end(None)
    sink.end(None)  # once; the second call does nothing
    sink.close()
    assert read_mcap(path)["count"] == 2
    with pytest.raises(RuntimeError):
        sink.write(Frame("a", tmp_path / "a.png", 0, None), _result())


def test_a_run_that_stops_leaves_no_mcap(tmp_path: Path) -> None:
    """Through run_depth_job: a bad frame (stamps going backwards) and Ctrl-C after two frames."""
    from undemon.errors import BadInputError
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator
    from undemon.runtime.depth_job import run_depth_job

    frames = sample_frames(3)
    estimator = DepthEstimator(ModelBundle.load(None, need=("disp",), threads=1, backend="onnxruntime",
                                                precision="fp32"))
    bag = write_bag(tmp_path / "b", frames, stamps_ns=[STAMP0_NS, STAMP0_NS + STEP_NS, STAMP0_NS])
    with pytest.raises(BadInputError, match="go backwards"):
        run_depth_job(with_bags([bag], TOPIC), tmp_path / "out", estimator, save=(), mcap=tmp_path / "out" / "d.mcap")
    assert not (tmp_path / "out").exists()

    good = write_bag(tmp_path / "g", frames)
    source = with_bags([good], TOPIC)
    real = source.frames

    def interrupted(rule: CameraRule, skip_bad: bool = False):
        for i, frame in enumerate(real(rule, skip_bad)):
            if i == 2:
                raise KeyboardInterrupt
            yield frame

    source.frames = interrupted
    with pytest.raises(KeyboardInterrupt):
        run_depth_job(source, tmp_path / "o2", estimator, save=("npy",), mcap=tmp_path / "o2" / "d.mcap")
    assert sorted(p.name for p in (tmp_path / "o2").iterdir()) == [".undemon-sources", "g_000000_depth.npy",
                                                                   "g_000001_depth.npy"]
    _no_leftovers(tmp_path)
    summary = run_depth_job(with_bags([good], TOPIC), tmp_path / "o3", estimator, save=(),
                            mcap=tmp_path / "o3" / "d.mcap")
    assert summary.images == 3 and sorted(p.name for p in (tmp_path / "o3").iterdir()) == ["d.mcap"]
    got = read_mcap(tmp_path / "o3" / "d.mcap")
    assert [m[2] for m in got["messages"]] == [STAMP0_NS + i * STEP_NS for i in range(3) for _ in range(2)]


def test_a_runner_that_ends_the_sinks_itself(tmp_path: Path) -> None:
    """The runner's own end(tail) before close() (the sink protocol with end) gives the same file."""
    path = tmp_path / "d.mcap"
    sink = McapDepthSink(path)
    sink.write(Frame("a", tmp_path / "a.png", 0, None), _result())
    sink.end("anything after the last frame")
    sink.close()
    assert read_mcap(path)["count"] == 2
