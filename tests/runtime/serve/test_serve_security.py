"""Security of a real ``undemon-serve``: loopback by default, a bearer token on everything but the
health checks and the static page (``--token`` or UNDEMON_SERVE_TOKEN), CORS off unless asked,
and no request that reaches a file by its path."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from serve_process import ServerProcess, server_fixture, start_server

ROOT = Path(__file__).resolve().parents[3]
STREET = ROOT / "samples" / "street.png"
PROTECTED = [("POST", "/depth"), ("POST", "/odometry"), ("GET", "/metrics"), ("GET", "/openapi.json"),
             ("GET", "/samples"), ("GET", "/samples/street.jpg")]
PUBLIC = ["/healthz", "/readyz", "/", "/docs", "/static/viewer.js"]


plain = server_fixture("--workers", "1")


env_token = server_fixture("--workers", "1", "--cors-origin", "http://app.example",
                           env={"UNDEMON_SERVE_TOKEN": "from-the-environment"})


def _listening_addresses(port: int) -> set[str]:
    """Local addresses in LISTEN state on ``port`` (Linux /proc/net/tcp and tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:
                found.add(addr)
    return found


def test_binds_to_loopback_by_default(plain: ServerProcess) -> None:
    assert plain.host == "127.0.0.1"
    assert _listening_addresses(plain.port) == {"0100007F"}  # 127.0.0.1, little-endian hex


def test_token_required_on_every_endpoint_but_health_and_page(env_token: ServerProcess) -> None:
    for method, path in PROTECTED:
        for headers in ({}, {"Authorization": "Bearer wrong"}, {"Authorization": "Basic from-the-environment"}):
            status, answer_headers, body = env_token.request(method, path, b"" if method == "POST" else None, headers)
            assert status == 401, (path, headers)
            assert json.loads(body)["status"] == 401 and answer_headers["www-authenticate"].startswith("Bearer")
    for path in PUBLIC:
        assert env_token.request("GET", path)[0] == 200, path
    good = {"Authorization": "Bearer from-the-environment"}
    status, _, body = env_token.request("POST", "/depth?format=json", STREET.read_bytes(),
                                        {"Content-Type": "image/png", **good})
    assert status == 200 and json.loads(body)["width"] == 1242
    assert env_token.request("GET", "/metrics", headers=good)[0] == 200


def test_token_on_the_websocket(env_token: ServerProcess) -> None:
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    url = f"ws://{env_token.host}:{env_token.port}/odometry/stream"
    with pytest.raises(InvalidStatus):
        with connect(url, open_timeout=10):
            pass
    with connect(url, open_timeout=10, additional_headers={"Authorization": "Bearer from-the-environment"}) as ws:
        ws.send("end")  # past the token, the service answers: no frames are refused by the frame-count rule
        assert json.loads(ws.recv(10)) == {"error": "the stream: 0 frames: the pose model needs at least 3",
                                           "status": 400}


def test_token_flag_wins_over_the_environment() -> None:
    srv = start_server("--workers", "1", "--token", "from-the-flag",
                       env={"UNDEMON_SERVE_TOKEN": "from-the-environment"})
    try:
        assert srv.request("GET", "/metrics", headers={"Authorization": "Bearer from-the-environment"})[0] == 401
        assert srv.request("GET", "/metrics", headers={"Authorization": "Bearer from-the-flag"})[0] == 200
        assert "token required" in "".join(srv.lines)
    finally:
        srv.stop()


def test_cors_off_unless_asked(plain: ServerProcess, env_token: ServerProcess) -> None:
    origin = {"Origin": "http://app.example"}
    status, headers, _ = plain.request("GET", "/healthz", headers=origin)
    assert status == 200 and not any(k.startswith("access-control-") for k in headers)
    preflight = {**origin, "Access-Control-Request-Method": "POST", "Access-Control-Request-Headers": "authorization"}
    status, headers, _ = plain.request("OPTIONS", "/depth", headers=preflight)
    assert status == 405 and not any(k.startswith("access-control-") for k in headers)
    # asked for (--cors-origin): that origin only, preflight answered without the token
    status, headers, _ = env_token.request("OPTIONS", "/depth", headers=preflight)
    assert status == 200 and headers["access-control-allow-origin"] == "http://app.example"
    status, headers, _ = env_token.request("GET", "/healthz", headers=origin)
    assert headers["access-control-allow-origin"] == "http://app.example"
    status, headers, _ = env_token.request("GET", "/healthz", headers={"Origin": "http://evil.example"})
    assert "access-control-allow-origin" not in headers


@pytest.mark.parametrize("path", ["/static/../../pyproject.toml", "/static/%2e%2e/%2e%2e/pyproject.toml",
                                  "/static/..%2f..%2fpyproject.toml", "/samples/..%2F..%2Fpyproject.toml",
                                  "/samples/%2Fetc%2Fpasswd", "/static//etc/passwd"])
def test_no_request_reaches_a_file_by_its_path(plain: ServerProcess, path: str) -> None:
    status, _, body = plain.request("GET", path)
    assert status == 404 and b"[project]" not in body and b"root:" not in body


def test_path_like_parameters_are_not_files(plain: ServerProcess) -> None:
    status, _, body = plain.request("POST", "/depth?path=/etc/passwd&image=samples/street.png", b"",
                                    {"Content-Type": "image/png"})
    assert status == 400 and "empty body" in json.loads(body)["error"]
