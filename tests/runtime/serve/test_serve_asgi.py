"""The app under a plain ASGI server (uvicorn's own command, ``--factory``), configured from the
environment: the same answers as ``undemon-serve``."""

from __future__ import annotations

import http.client
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

STREET = Path(__file__).resolve().parents[3] / "samples" / "street.png"


def test_uvicorn_factory_serves_the_app_with_the_environment_token() -> None:
    env = dict(os.environ, UNDEMON_SERVE_WORKERS="1", UNDEMON_SERVE_TOKEN="t0ken", UNDEMON_SERVE_QUEUE="3")
    proc = subprocess.Popen([sys.executable, "-m", "uvicorn", "--factory", "undemon.runtime.serve.asgi:app",
                             "--host", "127.0.0.1", "--port", "0", "--no-access-log"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stderr is not None
        port = None
        deadline = time.monotonic() + 120
        lines = []
        while port is None and time.monotonic() < deadline:
            line = proc.stderr.readline()
            assert line, "".join(lines)
            lines.append(line)
            match = re.search(r"running on http://127\.0\.0\.1:(\d+)", line)
            port = int(match.group(1)) if match else None
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        conn.request("GET", "/readyz")
        ready = json.loads(conn.getresponse().read())
        assert ready["workers"] == 1 and ready["queue_size"] == 3
        conn.request("POST", "/depth?format=json", STREET.read_bytes(), {"Content-Type": "image/png"})
        resp = conn.getresponse()
        assert resp.status == 401 and json.loads(resp.read())["status"] == 401
        conn.close()
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        conn.request("POST", "/depth?format=json", STREET.read_bytes(),
                     {"Content-Type": "image/png", "Authorization": "Bearer t0ken"})
        resp = conn.getresponse()
        assert resp.status == 200 and json.loads(resp.read())["width"] == 1242
        conn.close()
    finally:
        proc.terminate()
        proc.wait(30)
