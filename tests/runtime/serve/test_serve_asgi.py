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


def test_test_time_averaging_from_the_environment_reaches_every_worker(monkeypatch, tiny_model_dir: Path) -> None:
    import pytest

    from undemon.errors import BadInputError
    from undemon.runtime.serve.app import load_models
    from undemon.runtime.serve.asgi import config_from_env

    monkeypatch.setenv("UNDEMON_MODEL", str(tiny_model_dir))
    monkeypatch.setenv("UNDEMON_SERVE_WORKERS", "2")
    assert not config_from_env().mirror_average and not config_from_env().both_directions
    monkeypatch.setenv("UNDEMON_SERVE_MIRROR_AVERAGE", "1")
    monkeypatch.setenv("UNDEMON_SERVE_BOTH_DIRECTIONS", "true")
    config = config_from_env()
    assert config.mirror_average and config.both_directions
    models = load_models(config)
    assert len(models) == 2
    assert all(m.mirror_average and m.both_directions and m.pose_source().mirror_average for m in models)
    assert not any(m.pose_source().centre_principal_point for m in models)
    monkeypatch.setenv("UNDEMON_SERVE_CENTRE_PRINCIPAL_POINT", "1")
    assert all(m.pose_source().centre_principal_point for m in load_models(config_from_env()))
    monkeypatch.setenv("UNDEMON_SERVE_MIRROR_AVERAGE", "maybe")
    with pytest.raises(BadInputError, match="UNDEMON_SERVE_MIRROR_AVERAGE"):
        config_from_env()


def test_the_odometry_method_from_the_environment(monkeypatch) -> None:
    import pytest

    from undemon.errors import BadInputError
    from undemon.odometry_methods import DEFAULT
    from undemon.runtime.serve.asgi import config_from_env

    assert config_from_env().odometry_method == DEFAULT
    for method in ("network", "geometric", "auto"):
        monkeypatch.setenv("UNDEMON_SERVE_ODOMETRY_METHOD", method)
        assert config_from_env().odometry_method == method
    monkeypatch.setenv("UNDEMON_SERVE_ODOMETRY_METHOD", "pnp")
    with pytest.raises(BadInputError, match=r"^UNDEMON_SERVE_ODOMETRY_METHOD='pnp' must be one of auto, network, "
                                            r"geometric$"):
        config_from_env()
