"""Faults and bad input against a real ``undemon-serve``: each case gets a one-line JSON error with
a fitting status, and the server answers the next request."""

from __future__ import annotations

import json
import socket
import struct
import time
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest

from serve_process import ServerProcess, multipart, server_fixture

ROOT = Path(__file__).resolve().parents[3]
STREET = ROOT / "samples" / "street.png"
SMALL = cv2.imencode(".png", cv2.resize(cv2.imread(str(STREET)), (310, 94), interpolation=cv2.INTER_AREA))[1].tobytes()


server = server_fixture("--workers", "1")


#: one worker, no queue, a 1 s read timeout and a 4 MB upload limit
tight = server_fixture("--workers", "1", "--queue-size", "0", "--read-timeout", "1", "--max-upload-mb", "4")


def error_of(status: int, body: bytes) -> dict:
    """The one-line JSON error (and that it is one)."""
    assert b"\n" not in body.strip(), body
    answer = json.loads(body)
    assert set(answer) == {"error", "status"} and answer["status"] == status, answer
    return answer


def still_serving(server: ServerProcess) -> None:
    status, _, body = server.request("POST", "/depth?format=json", SMALL, {"Content-Type": "image/png"})
    assert status == 200, body
    assert json.loads(body)["width"] == 310


def post_depth(server: ServerProcess, data: bytes, ctype: str = "image/png", query: str = "") -> tuple[int, bytes]:
    status, _, body = server.request("POST", f"/depth{query}", data, {"Content-Type": ctype})
    return status, body


def raw_response(sock: socket.socket, timeout: float = 10) -> bytes:
    """What the server sends until it closes the connection (or ``timeout``)."""
    sock.settimeout(timeout)
    chunks = []
    try:
        while True:
            chunk = sock.recv(65536)
            if not chunk:
                break
            chunks.append(chunk)
            if b"\r\n\r\n" in b"".join(chunks) and b'"status"' in b"".join(chunks):
                break
    except (TimeoutError, ConnectionResetError):
        pass
    return b"".join(chunks)


def headers_for(length: int | None, ctype: str = "image/png", path: str = "/depth") -> bytes:
    size = f"Content-Length: {length}\r\n" if length is not None else "Transfer-Encoding: chunked\r\n"
    return f"POST {path} HTTP/1.1\r\nHost: localhost\r\nContent-Type: {ctype}\r\n{size}\r\n".encode()


def test_empty_body(server: ServerProcess) -> None:
    status, body = post_depth(server, b"")
    assert "empty body" in error_of(400, body)["error"]
    still_serving(server)


def test_text_file(server: ServerProcess) -> None:
    status, body = post_depth(server, b"these are not the pixels you are looking for\n" * 20)
    assert "not a PNG or JPEG" in error_of(415, body)["error"]
    still_serving(server)


def test_truncated_png(server: ServerProcess) -> None:
    data = STREET.read_bytes()
    status, body = post_depth(server, data[: len(data) // 2])
    assert "truncated PNG" in error_of(400, body)["error"]
    status, body = post_depth(server, data[:20])
    error_of(400, body)
    still_serving(server)


def _png_claiming(width: int, height: int) -> bytes:
    """A small valid PNG whose IHDR claims ``width`` x ``height`` (CRC fixed): a decompression bomb's header."""
    data = bytearray(cv2.imencode(".png", np.zeros((8, 8, 3), np.uint8))[1].tobytes())
    data[16:24] = struct.pack(">II", width, height)
    data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])))
    return bytes(data)


def test_decompression_bomb_is_refused_from_its_header(server: ServerProcess) -> None:
    status, body = post_depth(server, _png_claiming(20000, 20000))
    assert "megapixel" in error_of(413, body)["error"]
    status, body = post_depth(server, _png_claiming(5000, 4000))  # 20 MP: over the server's 16 MP default
    assert "16-megapixel limit" in error_of(413, body)["error"]
    still_serving(server)


def test_oversized_upload_is_refused_before_it_is_read(server: ServerProcess) -> None:
    with server.raw() as sock:
        sock.sendall(headers_for(1_000_000_000) + b"\x89PNG" + b"\0" * 1000)  # 1 GB announced, 1 kB sent
        reply = raw_response(sock)
    assert reply.startswith(b"HTTP/1.1 413 "), reply[:200]
    assert "larger than the" in error_of(413, reply.split(b"\r\n\r\n", 1)[1])["error"]
    still_serving(server)


def test_oversized_chunked_upload(tight: ServerProcess) -> None:
    with tight.raw() as sock:
        sock.sendall(headers_for(None))
        try:
            for _ in range(40):  # 40 chunks of 128 kB: over the 4 MB limit at the 33rd
                sock.sendall(b"20000\r\n" + b"\0" * 0x20000 + b"\r\n")
        except (BrokenPipeError, ConnectionResetError):
            pass
        reply = raw_response(sock)
    assert reply.startswith(b"HTTP/1.1 413 "), reply[:200]
    still_serving(tight)


def test_broken_video_leaves_no_temporary_file(server: ServerProcess) -> None:
    import tempfile

    before = set(Path(tempfile.gettempdir()).glob("undemon-serve-*"))
    for data in (b"", b"\0\0\0\x18ftypmp42" + b"\x13" * 5000):  # empty; an mp4 header and noise
        status, _, body = server.request("POST", "/odometry", data, {"Content-Type": "video/mp4"})
        message = error_of(400, body)["error"]
        assert "video" in message and tempfile.gettempdir() not in message  # no server path in the answer
    assert set(Path(tempfile.gettempdir()).glob("undemon-serve-*")) == before
    still_serving(server)


def test_wrong_content_type(server: ServerProcess) -> None:
    for ctype in ("text/plain", "application/json", "application/x-www-form-urlencoded"):
        status, body = post_depth(server, SMALL, ctype)
        assert "Content-Type" in error_of(415, body)["error"]
    status, _, body = server.request("POST", "/odometry", SMALL, {"Content-Type": "image/png"})
    error_of(415, body)
    still_serving(server)


def test_malformed_multipart(server: ServerProcess) -> None:
    status, body = post_depth(server, b"--x\r\nnothing", "multipart/form-data")  # no boundary
    assert "multipart" in error_of(400, body)["error"]
    status, body = post_depth(server, b"garbage without any boundary line", "multipart/form-data; boundary=zzz")
    assert "multipart" in error_of(400, body)["error"]
    form, ctype = multipart([("picture", "street.png", SMALL)])  # the wrong field name
    status, body = post_depth(server, form, ctype)
    assert "'image'" in error_of(400, body)["error"]
    form, ctype = multipart([("image", None, b"a text value")])
    status, body = post_depth(server, form, ctype)
    error_of(400, body)
    form, ctype = multipart([("image", "a.png", SMALL), ("image", "b.png", SMALL)])
    status, body = post_depth(server, form, ctype)
    assert "more than 1 file in one request" in error_of(413, body)["error"]
    form, ctype = multipart([("frames", "a.png", SMALL), ("frames", "b.png", SMALL[:50]), ("frames", "c.png", SMALL)])
    status, _, body = server.request("POST", "/odometry", form, {"Content-Type": ctype})
    assert "b.png: truncated PNG" in error_of(400, body)["error"]
    still_serving(server)


def test_too_few_frames_follow_the_pose_models_snippet(server: ServerProcess) -> None:
    """The bundled pose model takes 3-frame windows: 1 or 2 uploaded frames, and a stream ended
    after 2, are refused with the one rule's message; 3 frames give 3 poses."""
    from websockets.sync.client import connect

    for count in (1, 2):
        form, ctype = multipart([("frames", f"{i}.png", SMALL) for i in range(count)])
        status, _, body = server.request("POST", "/odometry", form, {"Content-Type": ctype})
        noun = "frame" if count == 1 else "frames"
        assert error_of(400, body)["error"] == f"the field 'frames': {count} {noun}: the pose model needs at least 3"
    form, ctype = multipart([("frames", f"{i}.png", SMALL) for i in range(3)])
    status, _, body = server.request("POST", "/odometry", form, {"Content-Type": ctype})
    assert status == 200 and json.loads(body)["frames"] == 3, body
    with connect(f"ws://{server.host}:{server.port}/odometry/stream", open_timeout=30) as ws:
        for _ in range(2):
            ws.send(SMALL)
            assert json.loads(ws.recv(30))["poses_known"] <= 2
        ws.send("end")
        answer = json.loads(ws.recv(30))
    assert answer == {"error": "the stream: 2 frames: the pose model needs at least 3", "status": 400}
    still_serving(server)


@pytest.mark.parametrize("query, words", [
    ("?fx=-700", "> 0"), ("?fx=0", "> 0"), ("?fx=nan", "not finite"),
    ("?fx=abc", "not a number"), ("?fx=700&cx=5000", "outside the 310x94 image"), ("?cy=40", "need fx"),
    ("?fx=1e999", "not finite")])
def test_impossible_intrinsics(server: ServerProcess, query: str, words: str) -> None:
    status, body = post_depth(server, SMALL, query=query)
    assert words in error_of(422, body)["error"]


def test_client_disconnecting_mid_upload(server: ServerProcess) -> None:
    before = server.metrics().count('code="499"')
    with server.raw() as sock:
        sock.sendall(headers_for(len(STREET.read_bytes())) + STREET.read_bytes()[:5000])
    deadline = time.monotonic() + 10
    while 'undemon_requests_total{path="/depth",code="499"}' not in server.metrics() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert server.metrics().count('code="499"') > before
    still_serving(server)


def test_client_too_slow_gets_408(tight: ServerProcess) -> None:
    start = time.monotonic()
    with tight.raw() as sock:
        sock.sendall(headers_for(100_000) + b"\x89PNG\r\n")
        reply = raw_response(sock, timeout=10)
    assert reply.startswith(b"HTTP/1.1 408 "), reply[:200]
    assert "did not arrive within 1 s" in error_of(408, reply.split(b"\r\n\r\n", 1)[1])["error"]
    assert time.monotonic() - start < 5
    still_serving(tight)


@pytest.mark.parametrize("sent", [b"", b"POST /depth HTTP/1.1\r\nHost: local"])
def test_client_too_slow_with_its_headers_is_cut_off(tight: ServerProcess, sent: bytes) -> None:
    start = time.monotonic()
    with tight.raw() as sock:
        sock.sendall(sent)
        assert raw_response(sock, timeout=10) == b""  # closed, nothing sent
    assert time.monotonic() - start < 5
    still_serving(tight)


def test_queue_full_gives_503_with_retry_after(tight: ServerProcess) -> None:
    """The one worker busy with a long odometry request and no queue: the next request gets 503."""
    import threading

    frames = [cv2.imencode(".jpg", cv2.imread(str(f))[::2, ::2], [cv2.IMWRITE_JPEG_QUALITY, 50])[1].tobytes()
              for f in sorted((ROOT / "samples" / "sequence" / "image_2").glob("*.png"))]
    form, ctype = multipart([("frames", f"{i:06d}.jpg", frames[i % 20]) for i in range(150)])
    assert len(form) < 4 * 1024 * 1024
    result: dict = {}
    worker = threading.Thread(target=lambda: result.update(
        answer=tight.request("POST", "/odometry", form, {"Content-Type": ctype}, timeout=120)))
    worker.start()
    deadline = time.monotonic() + 30
    while tight.json("GET", "/readyz")[1]["busy"] < 1 and worker.is_alive() and time.monotonic() < deadline:
        time.sleep(0.005)
    ready_status, ready = tight.json("GET", "/readyz")
    status, headers, body = tight.request("POST", "/depth", SMALL, {"Content-Type": "image/png"})
    assert worker.is_alive(), "the odometry request ended before the test could see its worker busy"
    worker.join(120)
    assert ready_status == 503 and ready["status"] == "busy"
    assert status == 503 and int(headers["retry-after"]) >= 1
    assert "queue is full" in error_of(503, body)["error"]
    assert result["answer"][0] == 200 and json.loads(result["answer"][2])["frames"] == 150
    assert "\nundemon_rejected_total 1\n" in tight.metrics()
    still_serving(tight)
