"""A real ``undemon-serve`` process on a free loopback port (torch made unimportable in it), and
small HTTP helpers over the standard library and raw sockets.

(tests/conftest.py puts this folder on sys.path.)
"""

from __future__ import annotations

import http.client
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

from child_signals import default_sigint
from torch_blocker import BLOCK_TORCH

__all__ = ["ServerProcess", "start_server", "multipart", "SERVE_WITHOUT_TORCH"]

SERVE_WITHOUT_TORCH = BLOCK_TORCH + """
from undemon.cli.serve import main
sys.argv[0] = "undemon-serve"
main()
"""
_LISTENING = re.compile(r"serving on http://(\S+):(\d+) ")


@dataclass
class ServerProcess:
    """A running server: ``request(...)`` over http.client, ``raw()`` for a socket to it.
    ``lines``: its stderr so far (read on a thread, so that the pipe never fills)."""

    proc: subprocess.Popen
    host: str
    port: int
    lines: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self.lines.append(line)

    def request(self, method: str, path: str, body: bytes | None = None, headers: dict[str, str] | None = None,
                timeout: float = 60) -> tuple[int, dict[str, str], bytes]:
        """(status, headers with lower-case names, body)."""
        conn = http.client.HTTPConnection(self.host, self.port, timeout=timeout)
        try:
            conn.request(method, path, body=body, headers=headers or {})
            resp = conn.getresponse()
            return resp.status, {k.lower(): v for k, v in resp.getheaders()}, resp.read()
        finally:
            conn.close()

    def json(self, method: str, path: str, body: bytes | None = None,
             headers: dict[str, str] | None = None) -> tuple[int, dict]:
        status, _, data = self.request(method, path, body, headers)
        return status, json.loads(data)

    def raw(self, timeout: float = 30) -> socket.socket:
        return socket.create_connection((self.host, self.port), timeout=timeout)

    def metrics(self, headers: dict[str, str] | None = None) -> str:
        return self.request("GET", "/metrics", headers=headers)[2].decode()

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 60) -> tuple[int, str]:
        """Send ``sig``; (exit code, all of stderr)."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(10)
        return self.proc.returncode, "".join(self.lines)


def start_server(*args: str, env: dict[str, str] | None = None, timeout: float = 120) -> ServerProcess:
    """``undemon-serve --port 0 ARGS`` in a process without torch, once it listens."""
    cmd = [sys.executable, "-c", SERVE_WITHOUT_TORCH, "--port", "0", *args]
    full_env = {k: v for k, v in os.environ.items() if k != "UNDEMON_SERVE_TOKEN"} | (env or {})
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=full_env,
                            preexec_fn=default_sigint)
    lines: list[str] = []
    deadline = time.monotonic() + timeout
    assert proc.stderr is not None
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            proc.wait(5)
            raise AssertionError(f"undemon-serve exited {proc.returncode} before listening: {''.join(lines)}")
        lines.append(line)
        match = _LISTENING.search(line)
        if match:
            return ServerProcess(proc, match.group(1), int(match.group(2)), lines)
    proc.kill()
    raise AssertionError(f"undemon-serve did not start within {timeout} s: {''.join(lines)}")


def server_fixture(*args: str, env: dict[str, str] | None = None):  # a pytest fixture
    """A module-scoped fixture: ``start_server(*args, env=env)``, stopped after the module's tests
    (``server = server_fixture("--workers", "2")`` in a test module)."""
    import pytest

    @pytest.fixture(scope="module")
    def fixture() -> Iterator[ServerProcess]:
        srv = start_server(*args, env=env)
        yield srv
        srv.stop()

    return fixture


def multipart(parts: list[tuple[str, str | None, bytes]], boundary: str = "undemonTestBoundary7") -> tuple[bytes, str]:
    """(body, content type) of a multipart form: ``(field, filename or None for a text field, data)``."""
    out = []
    for name, filename, data in parts:
        disposition = f'form-data; name="{name}"' + (f'; filename="{filename}"' if filename else "")
        kind = "Content-Type: application/octet-stream\r\n" if filename else ""
        out.append(f"--{boundary}\r\nContent-Disposition: {disposition}\r\n{kind}\r\n".encode() + data + b"\r\n")
    out.append(f"--{boundary}--\r\n".encode())
    return b"".join(out), f"multipart/form-data; boundary={boundary}"
