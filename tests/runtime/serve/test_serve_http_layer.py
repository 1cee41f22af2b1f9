"""A real ``undemon-serve`` at the HTTP layer and in its log: ``--access-log`` lines on stderr,
malformed requests answered in the one-line JSON of every error (and what stays the HTTP
server's plain text, as the README says), an implausible camera warned about as
``undemon-infer`` warns, tiny images refused, and each limit cited by its owner."""

from __future__ import annotations

import json
import struct
import time
import zlib
from pathlib import Path

import cv2
import numpy as np

from cli_checks import one_line_error, run
from serve_process import ServerProcess, server_fixture, start_server
from undemon.cli.infer import main as infer_main
from undemon.cli.serve import main as serve_main

ROOT = Path(__file__).resolve().parents[3]
STREET = ROOT / "samples" / "street.png"
SMALL = cv2.imencode(".png", cv2.resize(cv2.imread(str(STREET)), (310, 94), interpolation=cv2.INTER_AREA))[1].tobytes()

logged = server_fixture("--workers", "1", "--access-log")


def _stderr_line(server: ServerProcess, needle: str, timeout: float = 10) -> str | None:
    """The first stderr line of ``server`` holding ``needle`` (read on a thread: polled)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = [line for line in list(server.lines) if needle in line]
        if found:
            return found[0]
        time.sleep(0.05)
    return None


def _raw_exchange(server: ServerProcess, data: bytes) -> bytes:
    """Send ``data`` on a fresh connection; everything the server sends until it closes."""
    with server.raw(timeout=10) as sock:
        sock.sendall(data)
        chunks = []
        try:
            while chunk := sock.recv(65536):
                chunks.append(chunk)
        except (TimeoutError, ConnectionResetError):
            pass
    return b"".join(chunks)


def _split(reply: bytes) -> tuple[int, dict[str, str], bytes]:
    head, _, body = reply.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    headers = dict(line.split(": ", 1) for line in lines[1:])
    return int(lines[0].split()[1]), {k.lower(): v for k, v in headers.items()}, body


def _still_serving(server: ServerProcess) -> None:
    status, _, body = server.request("POST", "/depth?format=json", SMALL, {"Content-Type": "image/png"})
    assert status == 200, body


def test_access_log_has_each_request_line_on_stderr(logged: ServerProcess) -> None:
    assert logged.request("GET", "/healthz?probe=access-log")[0] == 200
    line = _stderr_line(logged, "/healthz?probe=access-log")
    assert line is not None and '"GET /healthz?probe=access-log HTTP/1.1" 200' in line, logged.lines
    status, _, _ = logged.request("POST", "/depth?probe=refused", b"", {"Content-Type": "image/png"})
    line = _stderr_line(logged, "/depth?probe=refused")
    assert status == 400 and line is not None and '"POST /depth?probe=refused HTTP/1.1" 400' in line


def test_without_access_log_no_request_is_logged() -> None:
    quiet = start_server("--workers", "1")
    try:
        assert quiet.request("GET", "/healthz?probe=quiet")[0] == 200
        time.sleep(0.5)
    finally:
        _, stderr = quiet.stop()
    assert "probe=quiet" not in stderr


def test_malformed_requests_get_the_one_line_json_error(logged: ServerProcess) -> None:
    cases = {b"GARBAGE\r\n\r\n": "illegal request line",
             b"GET /healthz HTTP/1.1\r\nHost: localhost\r\nno colon here\r\n\r\n": "illegal header line",
             b"GET /healthz HTTP/1.1\r\n\r\n": "Host",
             b"POST /depth HTTP/1.1\r\nHost: localhost\r\nContent-Length: lots\r\n\r\n": "Content-Length"}
    for sent, words in cases.items():
        status, headers, body = _split(_raw_exchange(logged, sent))
        assert status == 400 and headers["content-type"] == "application/json", (sent, headers)
        assert headers["connection"] == "close" and int(headers["content-length"]) == len(body)
        assert b"\n" not in body
        answer = json.loads(body)
        assert set(answer) == {"error", "status"} and answer["status"] == 400, answer
        assert answer["error"].startswith("malformed HTTP request: ") and words in answer["error"], answer
    _still_serving(logged)


def test_what_stays_the_http_layers_plain_text(logged: ServerProcess) -> None:
    """As the README says: a refused WebSocket handshake (the websockets library's answer) and the
    503 of --max-connections (uvicorn's) are plain text."""
    handshake = b"GET /odometry/stream HTTP/1.1\r\nHost: localhost\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\r\n"
    status, headers, body = _split(_raw_exchange(logged, handshake))
    assert status == 400 and headers["content-type"].startswith("text/plain"), headers
    assert b"WebSocket" in body
    crowded = start_server("--workers", "1", "--max-connections", "1")
    try:
        status, headers, body = crowded.request("GET", "/healthz")
    finally:
        crowded.stop()
    assert status == 503 and headers["content-type"].startswith("text/plain") and body == b"Service Unavailable"


def test_an_implausible_camera_is_warned_about_as_the_cli_does(logged: ServerProcess, tiny_model_dir: Path,
                                                               tmp_path: Path) -> None:
    image = tmp_path / "small.png"
    image.write_bytes(SMALL)
    res = run(infer_main, "depth", image, "--out", tmp_path / "out", "--model", tiny_model_dir, "--fx", "1e30")
    assert res.exit_code == 0, res.output
    cli_warnings = [ln for ln in res.output.splitlines() if ln.startswith("warning: ")]
    assert len(cli_warnings) == 1 and "implausible camera" in cli_warnings[0], res.output
    warning = cli_warnings[0].removeprefix("warning: ")
    status, headers, body = logged.request("POST", "/depth?format=json&fx=1e30", SMALL, {"Content-Type": "image/png"})
    assert status == 200, body
    assert headers["x-undemon-warning"] == warning
    assert json.loads(body)["warnings"] == [warning]
    assert _stderr_line(logged, cli_warnings[0]) is not None, logged.lines  # the server's log: the CLI's line
    status, headers, _ = logged.request("POST", "/depth?fx=1e30", SMALL, {"Content-Type": "image/png"})  # npy
    assert status == 200 and headers["x-undemon-warning"] == warning
    status, headers, body = logged.request("POST", "/depth?format=json&fx=300", SMALL, {"Content-Type": "image/png"})
    assert status == 200 and "x-undemon-warning" not in headers and json.loads(body)["warnings"] == []


def test_a_1x1_upload_is_refused(logged: ServerProcess) -> None:
    one = cv2.imencode(".png", np.full((1, 1, 3), 90, np.uint8))[1].tobytes()
    status, _, body = logged.request("POST", "/depth?format=json", one, {"Content-Type": "image/png"})
    answer = json.loads(body)
    assert status == 400 and answer["status"] == 400, answer
    assert "image is 1x1 pixels" in answer["error"] and "at least 2x1 pixels" in answer["error"], answer
    _still_serving(logged)


def _png_claiming(width: int, height: int) -> bytes:
    """A small valid PNG whose IHDR claims ``width`` x ``height`` (CRC fixed)."""
    data = bytearray(cv2.imencode(".png", np.zeros((8, 8, 3), np.uint8))[1].tobytes())
    data[16:24] = struct.pack(">II", width, height)
    data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])))
    return bytes(data)


def test_each_pixel_limit_is_cited_by_its_owner(logged: ServerProcess, tiny_model_dir: Path, tmp_path: Path) -> None:
    huge = _png_claiming(10000, 10000)  # 100 megapixels: over both limits
    status, _, body = logged.request("POST", "/depth", huge, {"Content-Type": "image/png"})
    message = json.loads(body)["error"]
    assert status == 413 and "(100.0 megapixels)" in message, message
    assert "the server's 16-megapixel limit" in message and "50-megapixel" not in message, message
    (tmp_path / "huge.png").write_bytes(huge)
    res = run(infer_main, "depth", tmp_path / "huge.png", "--out", tmp_path / "out", "--model", tiny_model_dir)
    line = one_line_error(res, 2, "huge.png: image is 10000x10000", "the 50-megapixel limit")
    assert "server" not in line
    res = run(serve_main, "--max-megapixels", "80", "--port", "0")
    one_line_error(res, 2, "--max-megapixels 80: more than the runtime's 50-megapixel image limit")
