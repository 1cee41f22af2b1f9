"""SIGTERM while a request is in flight: the server stops accepting, finishes it, exits 143."""

from __future__ import annotations

import json
import signal
import socket
import time
from pathlib import Path

import pytest

from serve_process import start_server

STREET = Path(__file__).resolve().parents[3] / "samples" / "street.png"


def test_sigterm_drains_in_flight_requests_and_exits_143() -> None:
    server = start_server("--workers", "1")
    data = STREET.read_bytes()
    in_flight = server.raw()
    in_flight.sendall(f"POST /depth?format=json HTTP/1.1\r\nHost: localhost\r\nContent-Type: image/png\r\n"
                      f"Content-Length: {len(data)}\r\n\r\n".encode() + data[:1000])
    deadline = time.monotonic() + 30
    while "\nundemon_in_flight 2\n" not in server.metrics() and time.monotonic() < deadline:
        time.sleep(0.02)  # until the server reads that request (2 in flight: it and this /metrics)
    server.proc.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + 10
    refused = False
    while time.monotonic() < deadline and not refused:  # new connections are refused once the listener closed
        try:
            socket.create_connection((server.host, server.port), timeout=1).close()
            time.sleep(0.05)
        except OSError:
            refused = True
    assert refused
    assert server.proc.poll() is None  # still finishing the request in flight
    in_flight.sendall(data[1000:])
    in_flight.settimeout(30)
    reply = b""
    while b"}" not in reply:
        chunk = in_flight.recv(65536)
        if not chunk:
            break
        reply += chunk
    in_flight.close()
    head, body = reply.split(b"\r\n\r\n", 1)
    assert head.startswith(b"HTTP/1.1 200 "), head
    assert json.loads(body)["width"] == 1242
    code, err = server.stop(timeout=30)
    assert code == 143, err
    assert err.strip().splitlines()[-1] == "interrupted (SIGTERM)"
    assert "Traceback" not in err


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130)])
def test_idle_server_stops_cleanly(sig: int, code: int) -> None:
    server = start_server("--workers", "1")
    assert server.json("GET", "/healthz")[0] == 200
    rc, err = server.stop(sig, timeout=30)
    assert rc == code and "Traceback" not in err, err
