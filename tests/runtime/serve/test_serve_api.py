"""The HTTP API of a real ``undemon-serve`` process (bundled model, no torch in it): the same
answers as ``undemon-infer``, every depth format, odometry from frames, a video and a WebSocket
stream, health, metrics and the OpenAPI description."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from serve_process import ServerProcess, multipart, server_fixture

ROOT = Path(__file__).resolve().parents[3]
STREET = ROOT / "samples" / "street.png"
SEQUENCE = ROOT / "samples" / "sequence"
VIDEO = ROOT / "runtime" / "serve" / "static" / "samples" / "sequence.mp4"


server = server_fixture("--workers", "2")


@pytest.fixture(scope="module")
def cli_depth(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli_depth")
    subprocess.run([sys.executable, "-m", "undemon.cli.infer", "depth", str(STREET), "--save", "npy,depth16,color",
                    "--out", str(out)], check=True, capture_output=True, timeout=300)
    return out


def post_image(server: ServerProcess, query: str = "", headers: dict[str, str] | None = None,
               data: bytes | None = None) -> tuple[int, dict[str, str], bytes]:
    return server.request("POST", f"/depth{query}", STREET.read_bytes() if data is None else data,
                          {"Content-Type": "image/png", **(headers or {})})


def test_start_up_prints_the_backend_lines(server: ServerProcess) -> None:
    text = "".join(server.lines)
    assert "backend: " in text and "(depth: disp" in text and "(ego-motion: pose" in text
    assert server.host == "127.0.0.1"


def test_depth_npy_and_png16_equal_undemon_infer(server: ServerProcess, cli_depth: Path) -> None:
    status, headers, body = post_image(server)
    assert status == 200 and headers["content-type"] == "application/x-npy"
    depth = np.load(io.BytesIO(body))
    assert depth.dtype == np.float32 and depth.shape == (375, 1242)
    np.testing.assert_array_equal(depth, np.load(cli_depth / "street_depth.npy"))
    assert headers["x-undemon-size"] == "1242x375" and headers["x-undemon-camera"].startswith("fx=721.538 ")
    status, headers, body = post_image(server, headers={"Accept": "image/png"})
    assert status == 200 and headers["content-type"] == "image/png"
    assert body == (cli_depth / "street_depth.png").read_bytes()
    status, headers, body = post_image(server, "?format=jpeg")
    assert status == 200 and headers["content-type"] == "image/jpeg"
    ours = cv2.imdecode(np.frombuffer(body, np.uint8), cv2.IMREAD_COLOR)
    theirs = cv2.imread(str(cli_depth / "street_disp.jpg"))
    np.testing.assert_array_equal(ours, theirs)


def test_depth_json_statistics_and_accept(server: ServerProcess, cli_depth: Path) -> None:
    status, headers, body = post_image(server, headers={"Accept": "text/html;q=0.9, application/json"})
    assert status == 200 and headers["content-type"] == "application/json"
    stats = json.loads(body)
    ref = np.load(cli_depth / "street_depth.npy")
    assert stats["width"] == 1242 and stats["height"] == 375 and stats["invalid_pixels"] == 0
    assert stats["depth_m"]["median"] == pytest.approx(float(np.median(ref)), rel=1e-6)
    assert stats["depth_m"]["min"] == pytest.approx(float(ref.min()), rel=1e-6)
    assert stats["camera"]["source"].startswith("model training camera scaled to 1242x375")
    assert "backend: " in stats["backend"]
    status, headers, body = post_image(server, headers={"Accept": "text/html"})
    assert status == 406 and json.loads(body)["status"] == 406


def test_intrinsics_scale_the_depth(server: ServerProcess, cli_depth: Path) -> None:
    ref = np.load(cli_depth / "street_depth.npy")
    status, headers, body = post_image(server, "?fx=360.769&cx=620&cy=180")
    assert status == 200 and headers["x-undemon-camera"] == "fx=360.769 fy=360.769 cx=620 cy=180"
    np.testing.assert_allclose(np.load(io.BytesIO(body)), ref * (360.769 / 721.5376999997952), rtol=1e-5)
    body, ctype = multipart([("image", "street.png", STREET.read_bytes()), ("fx", None, b"360.769")])
    status, headers, data = server.request("POST", "/depth?format=npy", body, {"Content-Type": ctype})
    assert status == 200 and headers["x-undemon-camera"].startswith("fx=360.769 fy=360.769 ")
    np.testing.assert_allclose(np.load(io.BytesIO(data)), ref * (360.769 / 721.5376999997952), rtol=1e-5)


def test_depth_of_a_jpeg_upload(server: ServerProcess) -> None:
    ok, jpeg = cv2.imencode(".jpg", cv2.imread(str(STREET)), [cv2.IMWRITE_JPEG_QUALITY, 95])
    status, _, body = server.request("POST", "/depth", jpeg.tobytes(), {"Content-Type": "image/jpeg"})
    assert status == 200 and np.load(io.BytesIO(body)).shape == (375, 1242)


@pytest.fixture(scope="module")
def cli_odometry(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("cli_odo")
    subprocess.run([sys.executable, "-m", "undemon.cli.infer", "odometry", str(SEQUENCE), "--out", str(out)],
                   check=True, capture_output=True, timeout=300)
    return out


def _frames() -> list[Path]:
    return sorted((SEQUENCE / "image_2").glob("*.png"))


def _calibration_fields() -> list[tuple[str, None, bytes]]:
    """fx, fy, cx, cy of the sequence's calib.txt (P2) as form fields: the camera the CLI reads there."""
    from undemon.formats.calib import camera_from_odometry_calib

    camera, _ = camera_from_odometry_calib(SEQUENCE / "calib.txt", 621, 188)
    return [(k, None, repr(getattr(camera, k)).encode()) for k in ("fx", "fy", "cx", "cy")]


def test_odometry_of_frames_equals_undemon_infer(server: ServerProcess, cli_odometry: Path) -> None:
    """The same frames, times and intrinsics (the geometric method uses them) give the CLI's files."""
    times = (SEQUENCE / "times.txt").read_bytes()
    body, ctype = multipart([("frames", f.name, f.read_bytes()) for f in _frames()] + [("times", None, times)]
                            + _calibration_fields())
    status, answer = server.json("POST", "/odometry", body, {"Content-Type": ctype})
    assert status == 200, answer
    assert answer["frames"] == 20 and answer["names"][:2] == ["000000", "000001"]
    assert answer["poses_kitti"] == (cli_odometry / "poses_kitti.txt").read_text()
    assert answer["poses_tum"] == (cli_odometry / "poses_tum.txt").read_text()
    positions = np.array(answer["poses"])[:, [3, 7, 11]]
    assert answer["path_length_m"] == pytest.approx(np.linalg.norm(np.diff(positions, axis=0), axis=1).sum())
    assert answer["timestamps"] == pytest.approx([float(t) for t in times.split()])


def test_odometry_of_a_video(server: ServerProcess) -> None:
    status, answer = server.json("POST", "/odometry", VIDEO.read_bytes(), {"Content-Type": "video/mp4"})
    assert status == 200, answer
    assert answer["frames"] == 20 and answer["timestamps_from"] == "video frame rate"
    assert answer["timestamps"][1] == pytest.approx(0.1) and answer["path_length_m"] > 1.0


def test_streaming_session_gives_the_batch_poses(server: ServerProcess) -> None:
    """A stream takes no intrinsics: its poses are those of an upload without them (the training camera)."""
    from websockets.sync.client import connect

    body, ctype = multipart([("frames", f.name, f.read_bytes()) for f in _frames()])
    status, batch = server.json("POST", "/odometry", body, {"Content-Type": ctype})
    assert status == 200, batch
    expected = np.array(batch["poses"])
    known = []
    with connect(f"ws://{server.host}:{server.port}/odometry/stream", open_timeout=30) as ws:
        ws.send("hello")
        assert json.loads(ws.recv(30))["status"] == 400  # text other than "end": an error, the session goes on
        for i, f in enumerate(_frames()):
            ws.send(f.read_bytes())
            answer = json.loads(ws.recv(30))
            assert answer["frame"] == i
            known += answer["new_poses"]
            assert answer["poses_known"] == len(known)
            if known:  # the pose so far: live
                np.testing.assert_allclose(answer["pose"], expected[len(known) - 1], atol=1e-7)
        ws.send(b"not an image")
        assert json.loads(ws.recv(30))["status"] == 415
        ws.send("end")
        final = json.loads(ws.recv(30))
    assert final["done"] and final["frames"] == 20
    np.testing.assert_allclose(np.array(final["poses"]), expected, atol=1e-7)


def test_health_readiness_and_metrics(server: ServerProcess) -> None:
    assert server.json("GET", "/healthz") == (200, {"status": "ok"})
    status, ready = server.json("GET", "/readyz")
    assert status == 200 and ready["status"] == "ready" and ready["workers"] == 2
    post_image(server, "?format=json")
    server.request("POST", "/depth", b"", {"Content-Type": "image/png"})
    text = server.metrics()
    assert 'undemon_requests_total{path="/depth",code="200"}' in text
    assert 'undemon_errors_total{code="400"}' in text
    assert 'undemon_request_duration_seconds_bucket{path="/depth",le="+Inf"}' in text
    assert "undemon_queue_depth 0" in text and "undemon_workers 2" in text


def test_openapi_and_docs_describe_every_endpoint(server: ServerProcess) -> None:
    status, doc = server.json("GET", "/openapi.json")
    assert status == 200 and doc["openapi"].startswith("3.")
    for path in ("/depth", "/odometry", "/odometry/stream", "/healthz", "/readyz", "/metrics"):
        assert path in doc["paths"]
    status, headers, page = server.request("GET", "/docs")
    assert status == 200 and b"POST /depth" in page and b"/odometry/stream" in page
    assert b"<script" not in page and b"https://" not in page and b"http://" not in page  # nothing from outside


def test_unknown_paths_and_methods_answer_json(server: ServerProcess) -> None:
    status, body = server.json("GET", "/nope")
    assert status == 404 and body["status"] == 404
    status, body = server.json("GET", "/depth")
    assert status == 405 and body["status"] == 405
