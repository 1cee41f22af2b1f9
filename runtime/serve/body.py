"""Reading request bodies within limits: size (413, from Content-Length before reading), time (408),
a client that goes away (``ClientGone``), content types (415) and multipart forms (400).
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import AsyncIterator

from starlette.datastructures import FormData, UploadFile
from starlette.formparsers import MultiPartException, MultiPartParser
from starlette.requests import Request

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.formats.image_check import image_size_from_header
from undemon.runtime.intrinsics import CameraFlags
from undemon.runtime.serve.errors import ClientGone, HttpError

__all__ = ["read_body", "media_type", "read_form", "check_image", "camera_from", "IMAGE_TYPES", "VIDEO_TYPES",
           "form_files"]

IMAGE_TYPES = ("image/png", "image/jpeg", "application/octet-stream")
VIDEO_TYPES = ("video/mp4", "video/x-msvideo", "video/quicktime", "video/x-matroska", "video/webm", "video/mpeg")
VIDEO_SUFFIX = {"video/mp4": ".mp4", "video/x-msvideo": ".avi", "video/quicktime": ".mov",
                "video/x-matroska": ".mkv", "video/webm": ".webm", "video/mpeg": ".mpg"}


def media_type(request: Request) -> str:
    """The request's Content-Type without parameters, lower case ("" when absent)."""
    return request.headers.get("content-type", "").split(";")[0].strip().lower()


async def read_body(request: Request, limit: int, timeout_s: float) -> bytes:
    """The whole body, at most ``limit`` bytes, arriving within ``timeout_s``.

    Raises:
        HttpError: 413 (a Content-Length over the limit: before reading any of it; or more bytes
            arriving), 408 (too slow), 400 (a Content-Length that is not a number).
        ClientGone: the client disconnected before the body was complete.
    """
    length = request.headers.get("content-length")
    if length is not None:
        try:
            declared = int(length)
        except ValueError:
            raise HttpError(400, f"Content-Length is not a number: {length[:40]!r}") from None
        if declared > limit:
            raise HttpError(413, f"upload of {declared} bytes is larger than the {limit}-byte limit")
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    chunks: list[bytes] = []
    size = 0
    while True:
        remaining = deadline - loop.time()
        try:
            if remaining <= 0:
                raise TimeoutError
            message = await asyncio.wait_for(request.receive(), remaining)
        except TimeoutError:
            raise HttpError(408, f"the request body did not arrive within {timeout_s:g} s "
                                 f"({size} bytes received)") from None
        if message["type"] == "http.disconnect":
            raise ClientGone()
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > limit:
            raise HttpError(413, f"upload larger than the {limit}-byte limit")
        chunks.append(chunk)
        if not message.get("more_body", False):
            return b"".join(chunks)


async def read_form(request: Request, body: bytes, max_files: int) -> FormData:
    """The multipart form of ``body`` (already read within the limits); 400 when malformed."""

    async def stream() -> AsyncIterator[bytes]:
        yield body

    try:
        parser = MultiPartParser(request.headers, stream(), max_files=max_files, max_fields=100)
        return await parser.parse()
    except MultiPartException as exc:
        if exc.message.startswith("Too many files"):
            raise HttpError(413, f"more than {max_files} file{'s' if max_files != 1 else ''} in one request") from None
        raise HttpError(400, f"malformed multipart body: {exc.message}") from None
    except Exception as exc:  # noqa: BLE001 - python-multipart's own errors on broken framing
        raise HttpError(400, f"malformed multipart body: {exc}") from None


async def form_files(form: FormData, name: str) -> list[tuple[str, bytes]]:
    """(filename, bytes) of each file under ``name``, in the order sent."""
    out = []
    for item in form.getlist(name):
        if not isinstance(item, UploadFile):
            raise HttpError(400, f"form field {name!r} must be a file, got a text value")
        out.append((item.filename or name, await item.read()))
    return out


def check_image(data: bytes, name: str, max_pixels: int) -> tuple[int, int]:
    """(width, height) of a PNG / JPEG upload from its header, before any decoding.

    Raises:
        HttpError: 400 empty, truncated or corrupt; 415 not a PNG or JPEG; 413 more than
            ``max_pixels`` pixels (a decompression bomb is refused here, unopened).
    """
    if not data:
        raise HttpError(400, f"{name}: empty body (0 bytes): send a PNG or JPEG image")
    try:
        size = image_size_from_header(data, name, max_pixels, owner="server")
    except BadInputError as exc:
        status = 413 if "megapixel" in str(exc) else 400
        raise HttpError(status, str(exc)) from None
    if size is None:
        raise HttpError(415, f"{name}: not a PNG or JPEG image (first bytes {data[:8]!r})")
    return size


def _number(value: str | None, name: str) -> float | None:
    if value is None or value == "":
        return None
    try:
        x = float(value)
    except ValueError:
        raise HttpError(422, f"intrinsics: {name}={value[:40]!r} is not a number") from None
    if not math.isfinite(x):
        raise HttpError(422, f"intrinsics: {name}={value[:40]!r} is not finite")
    return x


def camera_from(values: dict[str, str], width: int, height: int) -> Camera | None:
    """The camera of ``fx``/``fy``/``cx``/``cy`` (pixels of this image; None: not given, the model's
    training camera scaled to the image, as ``undemon-infer``). 422 for impossible intrinsics."""
    fx, fy, cx, cy = (_number(values.get(k), k) for k in ("fx", "fy", "cx", "cy"))
    try:
        flags = CameraFlags(fx, fy, cx, cy, name=_field_name)  # the command line's checks, the request's names
        if not flags.given:
            return None
        cam = flags.camera(width, height)
    except BadInputError as exc:
        raise HttpError(422, f"intrinsics: {exc}") from None
    return Camera(cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height, source="request fx/fy/cx/cy")


def _field_name(key: str) -> str:
    """How a request names an intrinsic: its query or form field, ``fx``."""
    return key
