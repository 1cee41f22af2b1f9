"""`undemon-serve`: depth and odometry over HTTP (needs the serve extra: starlette, uvicorn)."""

from __future__ import annotations

import socket
from pathlib import Path

import click

from undemon.backend_names import CHOICES as BACKEND_CHOICES
from undemon.cli.common import (
    Command,
    both_directions_option,
    centre_option,
    mirror_option,
    model_option,
    note_if_not_centred,
    run_cli,
    threads_option,
    version_option,
)
from undemon.cli.common import log as _log
from undemon.errors import BadInputError, OutputError
from undemon.odometry_methods import CHOICES as METHOD_CHOICES
from undemon.odometry_methods import DEFAULT as DEFAULT_METHOD
from undemon.precision import CHOICES as PRECISION_CHOICES

__all__ = ["main"]

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}
SERVE_MODULES = ("starlette", "uvicorn", "multipart")

EXAMPLES = """
\b
Examples:
  undemon-serve                                   # the bundled model on http://127.0.0.1:8000
  undemon-serve --model export/ --port 8080 --token "$(cat token.txt)"
  curl -s -H 'Content-Type: image/png' --data-binary @samples/street.png \\
       'http://127.0.0.1:8000/depth?format=json'
  curl -s -F image=@samples/street.png -o depth.npy http://127.0.0.1:8000/depth
\b
Endpoints: POST /depth (an image -> depth as .npy, KITTI 16-bit PNG, colour JPEG or JSON, by
format= or Accept), POST /odometry (a video or multipart frames -> poses, KITTI and TUM),
WebSocket /odometry/stream (frames one at a time -> the pose so far), GET /healthz, /readyz,
/metrics (Prometheus), /docs and /openapi.json; the page at / shows the depth, the 3D points
and trajectories.
\b
Load: --workers inference workers (one per core by default, each with its own copy of the
model) behind a queue of --queue-size requests; when it is full the answer is 503 with
Retry-After. Limits: --max-upload-mb (413 before reading), --max-megapixels (413 from the image
header), --read-timeout (408). Errors are one-line JSON: {"error": "...", "status": 400}, a
malformed request line or header too; the 503 of --max-connections and a refused WebSocket
handshake are the HTTP layer's plain text. --access-log: one line per request on stderr.
\b
Security: binds to 127.0.0.1 unless --host says otherwise; --token (or UNDEMON_SERVE_TOKEN)
requires 'Authorization: Bearer TOKEN' on every endpoint but /healthz, /readyz and the static
page; CORS is off unless --cors-origin is given. No request names a file on the server.
\b
A missing or broken --model folder stops the start with "error: ..." and exit code 2. SIGTERM
or Ctrl-C: stop accepting, finish the requests in flight (up to --drain-timeout), exit 143 / 130.
"""


def _check_extra() -> None:
    import importlib.util

    def absent(name: str) -> bool:
        try:
            return importlib.util.find_spec(name) is None
        except ImportError:
            return True

    missing = [m for m in SERVE_MODULES if absent(m)]
    if missing:
        raise BadInputError(f"undemon-serve needs {', '.join(missing)}, which the runtime install leaves out: "
                            f"install the serve extra with: pip install \"undemon[serve]\"")


def _check_megapixels(max_megapixels: float) -> None:
    """BadInputError for a --max-megapixels over the runtime's own limit (images larger than that
    are refused when decoded, citing that limit instead of the server's)."""
    from undemon.formats.image_check import MAX_IMAGE_PIXELS

    if max_megapixels * 1e6 > MAX_IMAGE_PIXELS:
        raise BadInputError(f"--max-megapixels {max_megapixels:g}: more than the runtime's "
                            f"{MAX_IMAGE_PIXELS / 1e6:g}-megapixel image limit")


def log_config(access_log: bool) -> dict:
    """uvicorn's logging (``logging.config.dictConfig``): its own messages from warning up, the
    access log (``--access-log``: one line per request at info level) and the service's warnings
    (logger ``undemon.serve``, lines as ``undemon-infer`` prints them), all on stderr."""
    from uvicorn.config import LOGGING_CONFIG

    config = {**LOGGING_CONFIG, "formatters": {**LOGGING_CONFIG["formatters"], "plain": {"format": "%(message)s"}}}
    config["handlers"] = {name: {**handler, "stream": "ext://sys.stderr"}
                          for name, handler in LOGGING_CONFIG["handlers"].items()}
    config["handlers"]["plain"] = {"formatter": "plain", "class": "logging.StreamHandler", "stream": "ext://sys.stderr"}
    config["loggers"] = {
        "uvicorn": {"handlers": ["default"], "level": "WARNING", "propagate": False},
        "uvicorn.error": {"level": "WARNING"},
        "uvicorn.access": {"handlers": ["access"], "level": "INFO" if access_log else "WARNING", "propagate": False},
        "undemon.serve": {"handlers": ["plain"], "level": "WARNING", "propagate": False},
    }
    return config


def _listen(host: str, port: int) -> socket.socket:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise OutputError(f"{host}:{port}: cannot listen there ({exc.strerror or exc})") from None
    sock.listen(512)
    sock.set_inheritable(True)
    return sock


@click.command(cls=Command, epilog=EXAMPLES, context_settings=CONTEXT)
@model_option()
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to listen on (0.0.0.0: every interface; put a token or a proxy in front).")
@click.option("--port", type=click.IntRange(0, 65535), default=8000, show_default=True,
              help="TCP port (0: a free one, printed at start).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Inference workers [one per core].")
@threads_option("cores / workers", "Inference threads per worker")
@click.option("--queue-size", type=click.IntRange(min=0), default=16, show_default=True,
              help="Requests that may wait for a worker; more are answered 503 with Retry-After.")
@click.option("--max-upload-mb", type=click.FloatRange(min=0, min_open=True), default=32.0, show_default=True,
              help="Largest request body (MB); larger ones get 413 before they are read.")
@click.option("--max-megapixels", type=click.FloatRange(min=0, min_open=True), default=16.0, show_default=True,
              help="Largest image (from its header, before decoding): 413 above it; at most the runtime's "
                   "image limit (undemon-infer's).")
@click.option("--max-frames", type=click.IntRange(min=2), default=2000, show_default=True,
              help="Most frames in one /odometry request.")
@click.option("--read-timeout", type=click.FloatRange(min=0, min_open=True), default=30.0, show_default=True,
              help="Seconds a request's headers, and then its body, may take to arrive (then the connection is "
                   "closed, or 408).")
@click.option("--max-connections", type=click.IntRange(min=1), default=64, show_default=True,
              help="Open connections at most (more: 503 from the HTTP server).")
@click.option("--drain-timeout", type=click.FloatRange(min=0), default=30.0, show_default=True,
              help="Seconds to finish the requests in flight after SIGTERM.")
@click.option("--token", envvar="UNDEMON_SERVE_TOKEN", default=None, show_envvar=True,
              help="Require 'Authorization: Bearer TOKEN' (all but /healthz, /readyz and the page).")
@click.option("--cors-origin", "cors_origins", multiple=True, metavar="ORIGIN",
              help="Allow browser scripts from ORIGIN (repeatable; '*' for any) [CORS off].")
@click.option("--backend", type=click.Choice(BACKEND_CHOICES), default="auto",
              show_default=True, help="Inference backend (as undemon-infer).")
@click.option("--precision", type=click.Choice(PRECISION_CHOICES), default="auto",
              show_default=True, help="Arithmetic (as undemon-infer).")
@click.option("--access-log", is_flag=True, default=False,
              help="Log every request on stderr (client, request line, status).")
@mirror_option("serve")
@both_directions_option
@centre_option
@click.option("--odometry-method", type=click.Choice(METHOD_CHOICES), default=DEFAULT_METHOD, show_default=True,
              help="How odometry steps are measured (as undemon-infer odometry --method).")
@version_option
@run_cli
def main(model: Path | None, host: str, port: int, workers: int | None, threads: int | None, queue_size: int,
         max_upload_mb: float, max_megapixels: float, max_frames: int, read_timeout: float, max_connections: int,
         drain_timeout: float, token: str | None, cors_origins: tuple[str, ...], backend: str, precision: str,
         access_log: bool, mirror_average: bool, both_directions: bool, centre_principal_point: bool,
         odometry_method: str) -> None:
    """Serve metric depth and odometry over HTTP, with a page to look at them."""
    _check_extra()
    import uvicorn

    from undemon.runtime.serve import ServeConfig, create_app
    from undemon.runtime.serve.app import load_models
    from undemon.runtime.serve.config import default_workers
    from undemon.runtime.serve.protocol import header_timeout_protocol

    if token is not None and not token.strip():
        raise BadInputError("--token / UNDEMON_SERVE_TOKEN is empty")
    _check_megapixels(max_megapixels)
    config = ServeConfig(model=model, backend=backend, precision=precision,
                         workers=workers or default_workers(), threads=threads, queue_size=queue_size,
                         max_upload_bytes=int(max_upload_mb * 1024 * 1024), max_pixels=int(max_megapixels * 1e6),
                         max_frames=max_frames, read_timeout_s=read_timeout, token=token.strip() if token else None,
                         cors_origins=tuple(cors_origins), mirror_average=mirror_average,
                         both_directions=both_directions, centre_principal_point=centre_principal_point,
                         odometry_method=odometry_method)
    sock = _listen(host, port)
    models = load_models(config)
    _log(models[0].describe())
    note_if_not_centred(centre_principal_point, models[0].pose_source())
    app = create_app(config, models)
    bound = sock.getsockname()[1]
    shown = f"[{host}]" if ":" in host else host
    _log(f"serving on http://{shown}:{bound} ({config.workers} workers x {config.worker_threads} threads, queue "
         f"{config.queue_size}{', token required' if config.token else ''}"
         f"{', CORS ' + ' '.join(cors_origins) if cors_origins else ''}); page at /, API at /docs")
    server = uvicorn.Server(uvicorn.Config(
        app, log_config=log_config(access_log), log_level=None, access_log=access_log, lifespan="off",
        limit_concurrency=max_connections,
        timeout_graceful_shutdown=drain_timeout, ws_max_size=config.max_upload_bytes, timeout_keep_alive=5,
        proxy_headers=False, server_header=False, http=header_timeout_protocol(read_timeout)))
    try:
        server.run(sockets=[sock])
    finally:
        app.state.service.pool.close()
        sock.close()


if __name__ == "__main__":
    main()
