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


class _Session:
    """One connection's odometry: its pose source, its odometry of the server's method, the poses so
    far, the first frame's size and the frame count."""

    def __init__(self, service: Any, ws: WebSocket) -> None:
        self.service, self.ws = service, ws
        self.source = WorkerPoseSource(service.snippet, service.target_index)
        method = service.config.odometry_method
        self.odo = (Odometry(self.source, service.config.both_directions) if method == "network"
                    else GeometricOdometry(self.source, fallback=FALLBACK[method]))
        self.poses: list[np.ndarray] = []
        self.size: tuple[int, int] | None = None
        self.frames = 0

    def path_length_m(self) -> float:
        """Length of the path so far (metres)."""
        return path_length(np.stack(self.poses)) if self.poses else 0.0

    async def send_error(self, status: int, message: str, **extra: Any) -> None:
        """An error answer; the session goes on (or the caller closes it)."""
        await self.ws.send_json(error_body(status, message) | extra)

    async def receive(self) -> dict | None:
        """The next message; None when the client left or was idle for ``IDLE_TIMEOUT_S`` (closed)."""
        try:
            message = await asyncio.wait_for(self.ws.receive(), IDLE_TIMEOUT_S)
        except TimeoutError:
            await self.ws.close(1001, f"no message for {IDLE_TIMEOUT_S:g} s")
            return None
        except WebSocketDisconnect:
            return None
        return None if message["type"] == "websocket.disconnect" else message

    async def end(self, text: str) -> bool:
        """The text message: ``end`` finishes the session (the last poses, then closed; True);
        anything else is an error answer (False: the session goes on)."""
        if text.strip() != "end":
            await self.send_error(400, "send frames as binary messages (PNG or JPEG), and the text 'end' to finish")
            return False
        try:
            new = await self.service.pool.run(lambda model: _finish(self.source, self.odo, model))
        except UndemonError as exc:
            await self.send_error(status_of(exc), str(exc))
            await self.ws.close(1000)
            return True
        except QueueFull as exc:
            await self.send_error(503, str(exc), retry_after=exc.retry_after)
            return False
        self.poses += new
        await self.ws.send_json({"done": True, "frames": self.frames, "poses": [pose_row(p) for p in self.poses],
                                 "path_length_m": self.path_length_m()})
        await self.ws.close(1000)
        return True

    async def frame(self, data: bytes | None) -> None:
        """A binary message: the next frame, checked, run on a free worker; its answer."""
        name, config = f"frame {self.frames}", self.service.config
        try:
            if data is None or len(data) > config.max_upload_bytes:
                raise HttpError(413, f"{name}: frame larger than the {config.max_upload_bytes}-byte limit")
            frame_size = _check(data, name, config.max_pixels)
            if self.size is not None and frame_size != self.size:
                raise HttpError(400, f"{name}: frame is {frame_size[0]}x{frame_size[1]} but the first frame is "
                                     f"{self.size[0]}x{self.size[1]} (one camera per session)")
            new = await self.service.pool.run(lambda model: _push(self.source, self.odo, model, data, name))
        except HttpError as exc:
            return await self.send_error(exc.status, exc.message)
        except QueueFull as exc:
            return await self.send_error(503, str(exc), retry_after=exc.retry_after)
        except UndemonError as exc:
            return await self.send_error(status_of(exc), str(exc))
        self.size = frame_size
        self.frames += 1
        self.poses += new
        await self.ws.send_json({"frame": self.frames - 1, "new_poses": [pose_row(p) for p in new],
                                 "pose": pose_row(self.poses[-1]) if self.poses else None,
                                 "poses_known": len(self.poses), "path_length_m": self.path_length_m()})


def stream_endpoint(service: Any) -> Callable[[WebSocket], Any]:
    """The WebSocket endpoint over ``service`` (``undemon.runtime.serve.app.Service``)."""

    async def odometry_stream(ws: WebSocket) -> None:
        await ws.accept()
        session = _Session(service, ws)
        while (message := await session.receive()) is not None:
            text = message.get("text")
            if text is not None:
                if await session.end(text):
                    return
            else:
                await session.frame(message.get("bytes"))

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
