"""runtime/live_view.py and undemon-infer odometry --foxglove: a WebSocket client of Foxglove's
protocol (the websockets package, not the SDK) on loopback subscribes to every advertised channel
and decodes what it receives with the advertised protobuf schemas: the channels, a pose per frame
with the frame's stamp, the path so far, the images and depth; the address rule (loopback unless
--foxglove-public) and a port in use are one line."""

from __future__ import annotations

import asyncio
import base64
import json
import socket
import struct
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("foxglove")
pytest.importorskip("websockets")
pytest.importorskip("rosbags")
pytest.importorskip("google.protobuf")

import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from cli_checks import one_line_error, run
from ros_bags import STAMP0_NS, STEP_NS, TOPIC, sample_frames, write_bag
from undemon.cli.infer import main
from undemon.errors import BadInputError, OutputError
from undemon.formats import read_kitti_poses
from undemon.formats.poses import quaternion_to_rotation
from undemon.runtime.live_view import (
    CAMERA_TOPIC,
    DEPTH_TOPIC,
    IMAGE_TOPIC,
    PATH_TOPIC,
    POINTS_TOPIC,
    POSE_TOPIC,
    TF_TOPIC,
    LiveView,
    listen_address,
)

FAST = ("--backend", "onnxruntime", "--precision", "fp32", "--threads", "1")
FRAMES = 4
TOPICS = {IMAGE_TOPIC: "foxglove.RawImage", DEPTH_TOPIC: "foxglove.RawImage",
          CAMERA_TOPIC: "foxglove.CameraCalibration", TF_TOPIC: "foxglove.FrameTransforms",
          POSE_TOPIC: "foxglove.PoseInFrame", PATH_TOPIC: "foxglove.PosesInFrame",
          POINTS_TOPIC: "foxglove.PointCloud"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _decoder(channel: dict):
    """A protobuf message class of an advertised channel (its schema: a FileDescriptorSet, base64)."""
    assert channel["encoding"] == "protobuf" and channel["schemaEncoding"] == "protobuf"
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in files.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


class Viewer(threading.Thread):
    """Connects (retrying until the server listens), subscribes to every channel it is told of and
    decodes each message until the server closes the connection or ``seconds`` pass."""

    def __init__(self, port: int, topics: int, seconds: float = 60.0) -> None:
        super().__init__(daemon=True)
        self.port, self.topics, self.seconds = port, topics, seconds
        self.channels: dict[str, dict] = {}
        self.received: dict[str, list] = {}
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            asyncio.run(self._session())
        except BaseException as exc:  # noqa: BLE001 - reported by the test
            self.error = exc

    async def _connect(self, deadline: float):
        while True:
            try:
                return await websockets.connect(f"ws://127.0.0.1:{self.port}", subprotocols=["foxglove.sdk.v1"],
                                                max_size=None)
            except OSError:
                if time.monotonic() > deadline:
                    raise
                await asyncio.sleep(0.05)

    async def _session(self) -> None:
        deadline = time.monotonic() + self.seconds
        ws = await self._connect(deadline)
        async with ws:
            while len(self.channels) < self.topics:
                message = json.loads(await asyncio.wait_for(ws.recv(), max(0.1, deadline - time.monotonic())))
                if message["op"] == "advertise":
                    self.channels.update({c["topic"]: c for c in message["channels"]})
            by_id = {}
            subscriptions = []
            for i, channel in enumerate(self.channels.values()):
                by_id[i] = (channel["topic"], _decoder(channel))
                subscriptions.append({"id": i, "channelId": channel["id"]})
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
            try:
                while time.monotonic() < deadline:
                    data = await asyncio.wait_for(ws.recv(), max(0.1, deadline - time.monotonic()))
                    if isinstance(data, bytes) and data[0] == 1:  # message data
                        sub, _log_time = struct.unpack_from("<IQ", data, 1)
                        topic, cls = by_id[sub]
                        self.received.setdefault(topic, []).append(cls.FromString(data[13:]))
            except websockets.ConnectionClosed:
                pass


def _ns(stamp) -> int:
    return stamp.seconds * 10**9 + stamp.nanos


def _matrix(pose) -> np.ndarray:
    q, p = pose.orientation, pose.position
    m = np.eye(4)
    m[:3, :3] = quaternion_to_rotation(np.array([q.x, q.y, q.z, q.w]))
    m[:3, 3] = [p.x, p.y, p.z]
    return m


def test_a_viewer_gets_every_channel_and_a_pose_per_frame(tmp_path: Path, tiny_model_dir: Path) -> None:
    frames = sample_frames(FRAMES)
    bag = write_bag(tmp_path / "rec", frames, "rgb8")
    port = _free_port()
    viewer = Viewer(port, len(TOPICS))
    viewer.start()
    out = tmp_path / "run"
    res = run(main, "odometry", bag, "--topic", TOPIC, "--out", out, "--model", tiny_model_dir, "--method", "network",
              "--foxglove", f"127.0.0.1:{port}", "--foxglove-wait", 20, "--points", 8, *FAST)
    assert res.exit_code == 0, res.output
    assert f"live view: ws://127.0.0.1:{port}" in res.output and "no viewer" not in res.output
    viewer.join(20)
    assert not viewer.is_alive() and viewer.error is None, viewer.error
    assert {t: c["schemaName"] for t, c in viewer.channels.items()} == TOPICS
    got = viewer.received
    stamps = [STAMP0_NS + i * STEP_NS for i in range(FRAMES)]
    poses = read_kitti_poses(out / "poses_kitti.txt")
    assert [_ns(m.timestamp) for m in got[POSE_TOPIC]] == stamps  # a pose per frame, with its stamp
    for i, m in enumerate(got[POSE_TOPIC]):
        assert m.frame_id == "odom"
        np.testing.assert_allclose(_matrix(m.pose), poses[i], rtol=1e-8, atol=1e-9)
    assert [len(m.poses) for m in got[PATH_TOPIC]] == list(range(1, FRAMES + 1))  # the path so far
    tf = [m.transforms[0] for m in got[TF_TOPIC]]
    assert [(t.parent_frame_id, t.child_frame_id) for t in tf] == [("odom", "cam_left")] * FRAMES
    for topic in (IMAGE_TOPIC, DEPTH_TOPIC, CAMERA_TOPIC, POINTS_TOPIC):
        assert [_ns(m.timestamp) for m in got[topic]] == stamps, topic
    image, depth = got[IMAGE_TOPIC][0], got[DEPTH_TOPIC][0]
    assert (image.encoding, image.width, image.height) == ("rgb8", 256, 128)
    np.testing.assert_array_equal(np.frombuffer(image.data, np.uint8).reshape(128, 256, 3), frames[0])
    assert (depth.encoding, depth.width, depth.height, depth.frame_id) == ("32FC1", 256, 128, "cam_left")
    values = np.frombuffer(depth.data, "<f4")
    assert values.size == 256 * 128 and np.nanmin(values) > 0
    cloud = got[POINTS_TOPIC][0]
    assert cloud.point_stride == 16 and [f.name for f in cloud.fields] == ["x", "y", "z", "red", "green", "blue",
                                                                           "alpha"]
    assert 0 < len(cloud.data) // 16 <= (128 // 8) * (256 // 8)
    assert list(got[CAMERA_TOPIC][0].K)[:3] == [200.0, 0.0, 127.0]


def test_the_address_rule() -> None:
    assert listen_address("8765") == ("127.0.0.1", 8765)
    assert listen_address("127.0.0.1:9000") == ("127.0.0.1", 9000)
    assert listen_address("localhost:9000") == ("localhost", 9000)
    assert listen_address("[::1]:9000") == ("::1", 9000)
    assert listen_address("0.0.0.0:9000", public=True) == ("0.0.0.0", 9000)
    for bad in ("0.0.0.0:9000", "192.168.1.4:8765", "example.org:1"):
        with pytest.raises(BadInputError, match="not a loopback address.*--foxglove-public"):
            listen_address(bad)
    for bad in ("127.0.0.1:", "127.0.0.1:http", "127.0.0.1:70000", ""):
        with pytest.raises(BadInputError, match="expected HOST:PORT"):
            listen_address(bad)


def test_cli_refuses_a_public_address_and_a_port_in_use_in_one_line(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    frames.mkdir()
    one_line_error(run(main, "odometry", frames, "--foxglove", "0.0.0.0:8765", "--out", tmp_path / "o"), 2,
                   "not a loopback address", "--foxglove-public")
    one_line_error(run(main, "odometry", frames, "--foxglove-public", "--out", tmp_path / "o"), 2,
                   "--foxglove-public: give --foxglove")
    assert not (tmp_path / "o").exists()
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        with pytest.raises(OutputError, match=f"127.0.0.1:{busy.getsockname()[1]}: cannot listen there"):
            LiveView("127.0.0.1", busy.getsockname()[1])


def test_no_viewer_within_the_wait_is_said_and_the_view_closes(tmp_path: Path) -> None:
    view = LiveView("127.0.0.1", 0)
    try:
        assert view.url == f"ws://127.0.0.1:{view.port}" and view.port > 0
        started = time.monotonic()
        assert view.wait_for_viewer(0.2) is False
        assert time.monotonic() - started < 2
    finally:
        view.close()
        view.close()  # once


def test_without_the_sdk_one_line_says_how_to_install_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for name in [m for m in sys.modules if m == "foxglove" or m.startswith("foxglove.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "foxglove", None)
    frames = tmp_path / "frames"
    frames.mkdir()
    one_line_error(run(main, "odometry", frames, "--foxglove", "8765", "--out", tmp_path / "o"), 2,
                   "the live view needs the foxglove-sdk package", 'pip install ".[live]"')
    assert not (tmp_path / "o").exists()
