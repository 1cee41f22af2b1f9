"""The bodies of the answers: depth as ``.npy``, KITTI 16-bit PNG, colour JPEG or JSON statistics;
odometry as JSON with KITTI and TUM poses (the same numbers ``undemon-infer`` writes)."""

from __future__ import annotations

import io
from collections.abc import Sequence

import cv2
import numpy as np

from undemon.formats.depth_png import encode_png16
from undemon.formats.poses import format_kitti_pose_line, format_tum_line
from undemon.runtime.depth import DepthResult
from undemon.runtime.intrinsics import camera_warning
from undemon.runtime.serve.errors import HttpError
from undemon.runtime.writers import JPEG_QUALITY, colorize_disparity
from undemon.trajectory import path_length

__all__ = ["DEPTH_FORMATS", "DEPTH_HEADERS", "choose_format", "encode_depth", "depth_headers", "depth_stats",
           "depth_warnings", "odometry_answer", "pose_row"]

#: format name -> media type of the answer
DEPTH_FORMATS = {"npy": "application/x-npy", "png16": "image/png", "jpeg": "image/jpeg", "json": "application/json"}
#: the headers ``depth_headers`` sets (exposed to scripts of other origins when CORS is on);
#: X-Undemon-Warning only when there is one (``undemon-infer``'s ``warning:`` line, without the prefix)
DEPTH_HEADERS = ("X-Undemon-Camera", "X-Undemon-Size", "X-Undemon-Invalid-Pixels", "X-Undemon-Warning")
_BY_TYPE = {v: k for k, v in DEPTH_FORMATS.items()} | {"application/octet-stream": "npy", "image/jpg": "jpeg"}


def choose_format(param: str | None, accept: str | None) -> str:
    """The depth format: the ``format`` parameter, else the first known type in ``Accept``, else npy.

    Raises HttpError 406 for an unknown ``format``, or an Accept header none of whose types we give.
    """
    if param:
        name = param.lower()
        if name not in DEPTH_FORMATS:
            raise HttpError(406, f"format={param[:40]!r}: choose one of {', '.join(DEPTH_FORMATS)}")
        return name
    if not accept:
        return "npy"
    wanted = []
    for i, part in enumerate(accept.split(",")):
        fields = [f.strip() for f in part.split(";")]
        q = 1.0
        for f in fields[1:]:
            if f.startswith("q="):
                try:
                    q = float(f[2:])
                except ValueError:
                    q = 0.0
        wanted.append((-q, i, fields[0].lower()))
    for neg_q, _, mtype in sorted(wanted):
        if neg_q >= 0:
            continue
        if mtype in _BY_TYPE:
            return _BY_TYPE[mtype]
        if mtype in ("*/*", "application/*"):
            return "npy"
        if mtype == "image/*":
            return "png16"
    raise HttpError(406, f"Accept {accept[:80]!r}: the depth is given as {', '.join(DEPTH_FORMATS.values())}")


def encode_depth(result: DepthResult, fmt: str) -> bytes:
    """The body of a depth answer in ``fmt`` (``DEPTH_FORMATS``); JSON is built by ``depth_stats``."""
    if fmt == "npy":
        buf = io.BytesIO()
        np.save(buf, np.asarray(result.depth_m, dtype=np.float32), allow_pickle=False)
        return buf.getvalue()
    if fmt == "png16":
        return encode_png16(result.depth_m)
    if fmt == "jpeg":
        ok, buf = cv2.imencode(".jpg", colorize_disparity(result.disparity_px),
                               [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        if not ok:
            raise HttpError(500, "JPEG encoding failed")
        return buf.tobytes()
    raise ValueError(fmt)


def depth_warnings(result: DepthResult) -> list[str]:
    """What ``undemon-infer`` warns about for this depth (an implausible camera: ``camera_warning``)."""
    warning = camera_warning(result.camera)
    return [] if warning is None else [warning]


def depth_headers(result: DepthResult) -> dict[str, str]:
    """Headers with the camera used and the size, so that a client can turn depth into points, and
    ``X-Undemon-Warning`` when ``depth_warnings`` has one."""
    cam = result.camera
    headers = {"X-Undemon-Camera": f"fx={cam.fx:.6g} fy={cam.fy:.6g} cx={cam.cx:.6g} cy={cam.cy:.6g}",
               "X-Undemon-Size": f"{cam.width}x{cam.height}",
               "X-Undemon-Invalid-Pixels": str(result.n_invalid)}
    warnings = depth_warnings(result)
    if warnings:
        headers["X-Undemon-Warning"] = "; ".join(warnings)
    return headers


def depth_stats(result: DepthResult, describe: str) -> dict:
    """JSON statistics of a depth map (metres) with the camera, the backend line and the warnings
    (``depth_warnings``; empty when none)."""
    depth = result.depth_m
    valid = depth[np.isfinite(depth)]
    cam = result.camera
    stats = {}
    if valid.size:
        p5, p50, p95 = (float(v) for v in np.percentile(valid, [5, 50, 95]))
        stats = {"min": float(valid.min()), "max": float(valid.max()), "mean": float(valid.mean()),
                 "median": p50, "p5": p5, "p95": p95}
    return {"width": int(cam.width), "height": int(cam.height),
            "camera": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy, "source": cam.source},
            "baseline_m": result.baseline_m, "depth_m": stats, "valid_pixels": int(valid.size),
            "invalid_pixels": int(result.n_invalid), "backend": describe, "warnings": depth_warnings(result)}


def pose_row(pose: np.ndarray) -> list[float]:
    """The 12 numbers of a camera-to-world pose (row-major 3x4 [R|t], metres), as in poses_kitti.txt."""
    return [float(v) for v in format_kitti_pose_line(pose).split()]


def odometry_answer(poses: np.ndarray, names: Sequence[str], timestamps: Sequence[float], timestamps_from: str,
                    describe: str) -> dict:
    """JSON of a trajectory: poses (KITTI rows), the KITTI and TUM files' text, path length, timestamps."""
    length = path_length(poses) if len(poses) else 0.0
    return {"frames": len(poses), "names": list(names), "timestamps": [float(t) for t in timestamps],
            "timestamps_from": timestamps_from, "path_length_m": length,
            "poses": [pose_row(p) for p in poses],
            "poses_kitti": "".join(format_kitti_pose_line(p) + "\n" for p in poses),
            "poses_tum": "".join(format_tum_line(t, p) + "\n" for t, p in zip(timestamps, poses)),
            "backend": describe}
