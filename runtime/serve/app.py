"""The Starlette app: routes, error answers, the worker pool, middleware (token, CORS, metrics).

Every error is one line of JSON, ``{"error": "...", "status": N}``, and the server goes on with
the next request: 400 bad input (empty, truncated, corrupt, malformed multipart), 401 no token,
406 an unknown answer format, 408 a body too slow to arrive, 413 too large (bytes or pixels),
415 a content type or file type we do not read, 422 impossible intrinsics, 503 + Retry-After
when the queue is full.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
from collections.abc import Awaitable, Callable, Sequence
from importlib import resources
from pathlib import Path

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import FileResponse, HTMLResponse, JSONResponse, PlainTextResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles

from undemon.errors import BadInputError, UndemonError
from undemon.runtime.image import decode_image
from undemon.runtime.odometry import check_frame_count
from undemon.runtime.serve.answers import (
    DEPTH_FORMATS,
    DEPTH_HEADERS,
    choose_format,
    depth_headers,
    depth_stats,
    depth_warnings,
    encode_depth,
    odometry_answer,
)
from undemon.runtime.serve.body import (
    IMAGE_TYPES,
    VIDEO_SUFFIX,
    VIDEO_TYPES,
    camera_from,
    check_image,
    form_files,
    media_type,
    read_body,
    read_form,
)
from undemon.runtime.serve.config import ServeConfig
from undemon.runtime.serve.errors import ClientGone, HttpError, error_body, status_of
from undemon.runtime.serve.metrics import CLIENT_GONE, Metrics, MetricsMiddleware
from undemon.runtime.serve.pool import InferencePool, QueueFull

__all__ = ["build_app", "load_models", "STATIC_DIR", "SAMPLES"]

STATIC_DIR = Path(str(resources.files("undemon.runtime.serve") / "static"))
#: the samples the page offers: name -> file in the package (no request names a path on the server)
SAMPLES = {"street.jpg": STATIC_DIR / "samples" / "street.jpg", "sequence.mp4": STATIC_DIR / "samples" / "sequence.mp4"}
_SAMPLE_TYPES = {".jpg": "image/jpeg", ".mp4": "video/mp4"}
#: the frame rate assumed without times or a video's rate (as ``undemon-infer odometry``)
DEFAULT_RATE_HZ = 10.0
#: the service's own log lines (warnings about a request, as undemon-infer prints them): stderr
LOG = logging.getLogger("undemon.serve")


def load_models(config: ServeConfig) -> list:
    """One ``Model`` per worker, depth and pose networks opened (errors show now: ``ModelError``)."""
    from undemon.runtime.api import Model

    models = []
    for _ in range(config.workers):
        model = Model.load(config.model, backend=config.backend, precision=config.precision,
                           threads=config.worker_threads, mirror_average=config.mirror_average,
                           both_directions=config.both_directions,
                           centre_principal_point=config.centre_principal_point)
        model.pose_source()
        models.append(model)
    return models


def _error(status: int, message: str, headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse(error_body(status, message), status_code=status, headers=headers)


def _api(handler: Callable[[Request], Awaitable[Response]]) -> Callable[[Request], Awaitable[Response]]:
    """Turn the handler's errors into one-line JSON answers."""

    async def endpoint(request: Request) -> Response:
        try:
            return await handler(request)
        except HttpError as exc:
            return _error(exc.status, exc.message, exc.headers)
        except QueueFull as exc:
            return _error(503, str(exc), {"Retry-After": str(exc.retry_after)})
        except ClientGone:
            return Response(status_code=CLIENT_GONE)
        except UndemonError as exc:
            return _error(status_of(exc), str(exc))
        except MemoryError:
            return _error(503, "out of memory for this request; retry later or send a smaller one",
                          {"Retry-After": "5"})
        except Exception as exc:  # a bug: one line, and the server goes on
            if os.environ.get("UNDEMON_TRACEBACK"):
                raise
            return _error(500, f"internal error ({type(exc).__name__}: {exc})")

    endpoint.__name__ = handler.__name__
    endpoint.__doc__ = handler.__doc__
    return endpoint


class Service:
    """The handlers, over one config, worker pool and metrics."""

    def __init__(self, config: ServeConfig, models: list) -> None:
        self.config = config
        self.pool = InferencePool(models, config.queue_size)
        self.metrics = Metrics()
        self.describe = models[0].describe()
        pose = models[0].pose_source()
        self.snippet, self.target_index = int(pose.snippet), int(pose.target_index)

    async def _accepted(self, request: Request, types: Sequence[str], wanted: str) -> tuple[str, bytes]:
        """(media type, body) of a request sent as multipart/form-data or one of ``types`` (else 415:
        "send ``wanted``"), read once a worker or a queue place is free (else 503)."""
        mtype = media_type(request)
        if mtype != "multipart/form-data" and mtype not in types:
            raise HttpError(415, f"Content-Type {mtype or '(none)'!r}: send {wanted}")
        self.pool.check()
        return mtype, await read_body(request, self.config.max_upload_bytes, self.config.read_timeout_s)

    async def depth(self, request: Request) -> Response:
        """POST /depth: image bytes (or multipart field ``image``) -> depth in the chosen format."""
        fmt = choose_format(request.query_params.get("format"), request.headers.get("accept"))
        mtype, body = await self._accepted(request, IMAGE_TYPES, "image/png, image/jpeg, application/octet-stream or "
                                                                 "multipart/form-data with a field 'image'")
        params = {k: v for k, v in request.query_params.items() if k in ("fx", "fy", "cx", "cy")}
        if mtype == "multipart/form-data":
            form = await read_form(request, body, max_files=1)
            files = await form_files(form, "image")
            if len(files) != 1:
                raise HttpError(400, "multipart body: send one file in the field 'image'")
            name, data = files[0]
            params |= {k: str(form[k]) for k in ("fx", "fy", "cx", "cy") if k in form}
        else:
            name, data = "upload", body
        width, height = check_image(data, name, self.config.max_pixels)
        camera = camera_from(params, width, height)

        def job(model) -> tuple[bytes, dict[str, str], list[str]]:  # noqa: ANN001 - undemon.runtime.api.Model
            result = model.depth(decode_image(data, name), camera)
            if fmt == "json":
                stats = depth_stats(result, model.describe())
                content = json.dumps(stats, separators=(",", ":")).encode()
            else:
                content = encode_depth(result, fmt)
            return content, depth_headers(result), depth_warnings(result)

        content, headers, warnings = await self.pool.run(job)
        for warning in warnings:  # the line undemon-infer prints
            LOG.warning("warning: %s", warning)
        return Response(content, media_type=DEPTH_FORMATS[fmt], headers=headers)

    async def odometry(self, request: Request) -> Response:
        """POST /odometry: a video, or multipart frames (field ``frames``, in time order) -> JSON trajectory."""
        mtype, body = await self._accepted(request, VIDEO_TYPES,
                                           f"a video ({', '.join(VIDEO_TYPES[:3])}, ...) or multipart/form-data "
                                           "with the frames in fields 'frames'")
        if mtype in VIDEO_TYPES:
            return await self._odometry_video(body, VIDEO_SUFFIX[mtype])
        form = await read_form(request, body, max_files=self.config.max_frames)
        frames = await form_files(form, "frames")
        check_frame_count(len(frames), self.snippet, "the field 'frames'")
        first = None
        for name, data in frames:
            size = check_image(data, name, self.config.max_pixels)
            first = first or size
            if size != first:
                raise HttpError(400, f"{name}: frame is {size[0]}x{size[1]} but the first frame is "
                                     f"{first[0]}x{first[1]} (one camera per sequence)")
        times_text = form.get("times")
        if times_text is not None:
            try:
                times = [float(t) for t in str(times_text).split()]
            except ValueError:
                raise HttpError(400, "times: whitespace-separated seconds, one per frame") from None
            if len(times) < len(frames):
                raise HttpError(400, f"times: {len(times)} values for {len(frames)} frames")
            source = "request times"
        else:
            times, source = [i / DEFAULT_RATE_HZ for i in range(len(frames))], "frame index / 10 Hz"
        camera = camera_from({k: str(form[k]) for k in ("fx", "fy", "cx", "cy") if k in form}, *first)

        def job(model) -> dict:  # noqa: ANN001
            images = [decode_image(data, name) for name, data in frames]
            poses = model.odometry(images, method=self.config.odometry_method, camera=camera).poses
            return odometry_answer(poses, [Path(n).stem for n, _ in frames], times[:len(poses)], source,
                                   model.describe())

        return JSONResponse(await self.pool.run(job))

    async def _odometry_video(self, body: bytes, suffix: str) -> Response:
        if not body:
            raise HttpError(400, "empty body (0 bytes): send a video")
        # a private temporary file (OpenCV reads videos from files); removed when the job ends
        fd, tmp = tempfile.mkstemp(prefix="undemon-serve-", suffix=suffix)
        with os.fdopen(fd, "wb") as f:
            f.write(body)

        def job(model) -> dict:  # noqa: ANN001
            from undemon.runtime.inputs import VideoReader

            try:
                reader = VideoReader(tmp)
                if reader.frame_count > self.config.max_frames:
                    raise HttpError(413, f"video has {reader.frame_count} frames, more than the "
                                         f"{self.config.max_frames}-frame limit")
                traj = model.odometry(tmp, method=self.config.odometry_method)
            except BadInputError as exc:
                raise HttpError(400, str(exc).replace(tmp, "video")) from None
            finally:
                os.unlink(tmp)
            n = len(traj.poses)
            rate, source = (reader.fps, "video frame rate") if reader.fps > 0 else (DEFAULT_RATE_HZ,
                                                                                    "frame index / 10 Hz")
            return odometry_answer(traj.poses, traj.names, [i / rate for i in range(n)], source, model.describe())

        try:
            return JSONResponse(await self.pool.run(job))
        except QueueFull:
            os.unlink(tmp)
            raise

    async def healthz(self, request: Request) -> Response:
        """GET /healthz: the process answers."""
        return JSONResponse({"status": "ok"})

    async def readyz(self, request: Request) -> Response:
        """GET /readyz: the models are loaded and the queue has room (503 while it is full)."""
        full = self.pool.busy >= self.pool.workers and self.pool.waiting >= self.pool.queue_size
        body = {"status": "busy" if full else "ready", "workers": self.pool.workers, "busy": self.pool.busy,
                "queue_depth": self.pool.waiting, "queue_size": self.pool.queue_size, "backend": self.describe}
        return JSONResponse(body, status_code=503 if full else 200)

    async def metrics_text(self, request: Request) -> Response:
        """GET /metrics: Prometheus text."""
        return PlainTextResponse(self.metrics.render(self.pool), media_type="text/plain; version=0.0.4")

    async def samples(self, request: Request) -> Response:
        """GET /samples: the bundled samples' names."""
        return JSONResponse({"samples": sorted(SAMPLES)})

    async def sample(self, request: Request) -> Response:
        """GET /samples/{name}: one bundled sample (by name only)."""
        name = request.path_params["name"]
        if name not in SAMPLES:
            raise HttpError(404, f"no sample {name[:60]!r}; see /samples")
        path = SAMPLES[name]
        return FileResponse(path, media_type=_SAMPLE_TYPES[path.suffix])

    async def openapi(self, request: Request) -> Response:
        """GET /openapi.json."""
        from undemon.runtime.serve.openapi import schema

        return JSONResponse(schema())


async def _page(request: Request) -> Response:
    return FileResponse(STATIC_DIR / "index.html", media_type="text/html")


async def _docs(request: Request) -> Response:
    from undemon.runtime.serve.openapi import docs_html

    return HTMLResponse(docs_html())


def build_app(config: ServeConfig, models: list | None = None) -> Starlette:
    """The ASGI app (see the module docstring); ``models`` default to ``load_models(config)``."""
    from undemon.runtime.serve.stream import stream_endpoint

    service = Service(config, models if models is not None else load_models(config))
    for name in ("python_multipart", "multipart"):  # malformed bodies are answered 400; no log line each
        logging.getLogger(name).setLevel(logging.ERROR)

    async def not_found(request: Request, exc: Exception) -> Response:
        status = getattr(exc, "status_code", 404)
        return _error(status, f"{request.method} {request.url.path}: {getattr(exc, 'detail', 'not found')}")

    routes = [
        Route("/", _page, methods=["GET"]),
        Route("/docs", _docs, methods=["GET"]),
        Route("/openapi.json", _api(service.openapi), methods=["GET"]),
        Route("/depth", _api(service.depth), methods=["POST"]),
        Route("/odometry", _api(service.odometry), methods=["POST"]),
        WebSocketRoute("/odometry/stream", stream_endpoint(service)),
        Route("/healthz", service.healthz, methods=["GET"]),
        Route("/readyz", service.readyz, methods=["GET"]),
        Route("/metrics", service.metrics_text, methods=["GET"]),
        Route("/samples", _api(service.samples), methods=["GET"]),
        Route("/samples/{name}", _api(service.sample), methods=["GET"]),
        Mount("/static", StaticFiles(directory=STATIC_DIR), name="static"),
    ]
    app = Starlette(routes=routes, exception_handlers={404: not_found, 405: not_found})
    app.state.service = service
    if config.token:
        from undemon.runtime.serve.auth import TokenMiddleware

        app.add_middleware(TokenMiddleware, token=config.token)
    app.add_middleware(MetricsMiddleware, metrics=service.metrics)
    if config.cors_origins:
        from starlette.middleware.cors import CORSMiddleware

        app.add_middleware(CORSMiddleware, allow_origins=list(config.cors_origins), allow_methods=["GET", "POST"],
                           allow_headers=["Authorization", "Content-Type", "Accept"],
                           expose_headers=list(DEPTH_HEADERS))
    return app
