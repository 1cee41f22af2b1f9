"""``/odometry/stream``: a WebSocket odometry session. Frames arrive one at a time (binary
messages, PNG or JPEG); each answer (JSON) holds the poses that frame made known and the latest
pose so far, so that a robot can follow the trajectory live. The text message ``end`` finishes the
session (the last poses of a longer snippet) and closes it.

The session's state (the window of frames) lives in this connection only, so a load balancer
needs no session affinity: a WebSocket stays on its server. Each frame runs on whichever
inference worker is free.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

import numpy as np
from starlette.websockets import WebSocket, WebSocketDisconnect

from undemon.errors import UndemonError
from undemon.odometry_methods import FALLBACK
from undemon.runtime.geometric import GeometricOdometry
from undemon.runtime.image import decode_image
from undemon.runtime.odometer import push_with_depth
from undemon.runtime.odometry import Odometry
from undemon.runtime.serve.answers import pose_row
from undemon.runtime.serve.errors import HttpError, error_body, status_of
from undemon.runtime.serve.pool import QueueFull
from undemon.trajectory import path_length

__all__ = ["stream_endpoint", "WorkerPoseSource", "IDLE_TIMEOUT_S"]

#: a session without a message for this long is closed
IDLE_TIMEOUT_S = 120.0


class WorkerPoseSource:
    """A ``PoseSource`` whose network is the pose network of the worker running the current frame
    (every worker loads the same model folder, so prepared frames are interchangeable)."""

    def __init__(self, snippet: int, target_index: int) -> None:
        self.snippet, self.target_index = snippet, target_index
        self.current: Any = None

    def prepare(self, frame: np.ndarray) -> Any:
        return self.current.prepare(frame)

    def relative_poses(self, window: Any) -> np.ndarray:
        return self.current.relative_poses(window)


def stream_endpoint(service: Any) -> Callable[[WebSocket], Any]:
    """The WebSocket endpoint over ``service`` (``undemon.runtime.serve.app.Service``)."""

    async def odometry_stream(ws: WebSocket) -> None:
        await ws.accept()
        source = WorkerPoseSource(service.snippet, service.target_index)
        method = service.config.odometry_method
        odo = (Odometry(source, service.config.both_directions) if method == "network"
               else GeometricOdometry(source, fallback=FALLBACK[method]))
        poses: list[np.ndarray] = []
        size: tuple[int, int] | None = None
        frames = 0

        def path_length_m() -> float:
            return path_length(np.stack(poses)) if poses else 0.0

        async def send_error(status: int, message: str, **extra: Any) -> None:
            await ws.send_json(error_body(status, message) | extra)

        while True:
            try:
                message = await asyncio.wait_for(ws.receive(), IDLE_TIMEOUT_S)
            except TimeoutError:
                await ws.close(1001, f"no message for {IDLE_TIMEOUT_S:g} s")
                return
            except WebSocketDisconnect:
                return
            if message["type"] == "websocket.disconnect":
                return
            text, data = message.get("text"), message.get("bytes")
            if text is not None:
                if text.strip() != "end":
                    await send_error(400, "send frames as binary messages (PNG or JPEG), and the text 'end' to finish")
                    continue
                try:
                    new = await service.pool.run(lambda model: _finish(source, odo, model))
                except UndemonError as exc:
                    await send_error(status_of(exc), str(exc))
                    await ws.close(1000)
                    return
                except QueueFull as exc:
                    await send_error(503, str(exc), retry_after=exc.retry_after)
                    continue
                poses += new
                await ws.send_json({"done": True, "frames": frames, "poses": [pose_row(p) for p in poses],
                                    "path_length_m": path_length_m()})
                await ws.close(1000)
                return
            name = f"frame {frames}"
            try:
                if data is None or len(data) > service.config.max_upload_bytes:
                    raise HttpError(413, f"{name}: frame larger than the {service.config.max_upload_bytes}-byte "
                                         "limit")
                frame_size = _check(data, name, service.config.max_pixels)
                if size is not None and frame_size != size:
                    raise HttpError(400, f"{name}: frame is {frame_size[0]}x{frame_size[1]} but the first frame is "
                                         f"{size[0]}x{size[1]} (one camera per session)")
                new = await service.pool.run(lambda model, data=data, name=name: _push(source, odo, model, data, name))
            except HttpError as exc:
                await send_error(exc.status, exc.message)
                continue
            except QueueFull as exc:
                await send_error(503, str(exc), retry_after=exc.retry_after)
                continue
            except UndemonError as exc:
                await send_error(status_of(exc), str(exc))
                continue
            size = frame_size
            frames += 1
            poses += new
            await ws.send_json({"frame": frames - 1, "new_poses": [pose_row(p) for p in new],
                                "pose": pose_row(poses[-1]) if poses else None, "poses_known": len(poses),
                                "path_length_m": path_length_m()})

    return odometry_stream


def _check(data: bytes, name: str, max_pixels: int) -> tuple[int, int]:
    from undemon.runtime.serve.body import check_image

    return check_image(data, name, max_pixels)


def _push(source: WorkerPoseSource, odo: Odometry | GeometricOdometry, model: Any, data: bytes,
          name: str) -> list[np.ndarray]:
    """The frame's poses on this worker: the geometric methods run its depth network here too."""
    source.current = model.pose_source()
    if isinstance(odo, GeometricOdometry):
        return push_with_depth(odo, model.depth_estimator(), decode_image(data, name), None, name)
    return odo.push(decode_image(data, name))


def _finish(source: WorkerPoseSource, odo: Odometry | GeometricOdometry, model: Any) -> list[np.ndarray]:
    source.current = model.pose_source()
    return odo.finish("the stream")
