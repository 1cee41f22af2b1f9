"""The OpenAPI 3.1 description of the service (``/openapi.json``) and its page (``/docs``, rendered
here: the page loads nothing from outside)."""

from __future__ import annotations

import html

from undemon import __version__

__all__ = ["schema", "docs_html"]

_ERROR = {"description": "one-line JSON error", "content": {"application/json": {"schema": {
    "type": "object", "properties": {"error": {"type": "string"}, "status": {"type": "integer"}}}}}}
_INTRINSICS = [{"name": k, "in": "query", "required": False, "schema": {"type": "number"},
                "description": d} for k, d in (
    ("fx", "focal length x in pixels of this image [the model's training camera scaled to the image]"),
    ("fy", "focal length y in pixels [= fx]"), ("cx", "principal point x in pixels [image centre]"),
    ("cy", "principal point y in pixels [image centre]"))]
_BINARY = {"schema": {"type": "string", "format": "binary"}}


def _errors(*codes: int) -> dict:
    return {str(c): _ERROR for c in codes}


#: POST /depth
_DEPTH = {"post": {
    "summary": "Metric depth of one image",
    "description": "The body is a PNG or JPEG (or multipart/form-data with a file field 'image' and "
                   "optional fields fx, fy, cx, cy). The answer format comes from 'format' or Accept: "
                   "npy (application/x-npy, float32 metres, NaN invalid; the default), png16 "
                   "(image/png, KITTI uint16 metres x 256, 0 invalid), jpeg (image/jpeg, colour "
                   "disparity), json (statistics). Headers X-Undemon-Camera (fx fy cx cy used) and "
                   "X-Undemon-Size; X-Undemon-Warning (and 'warnings' in JSON) for an implausible "
                   "camera, as undemon-infer warns.",
    "parameters": [{"name": "format", "in": "query", "required": False,
                    "schema": {"type": "string", "enum": ["npy", "png16", "jpeg", "json"]}},
                   *_INTRINSICS],
    "requestBody": {"required": True, "content": {
        "image/png": _BINARY, "image/jpeg": _BINARY, "application/octet-stream": _BINARY,
        "multipart/form-data": {"schema": {"type": "object", "required": ["image"], "properties": {
            "image": {"type": "string", "format": "binary"}, "fx": {"type": "number"},
            "fy": {"type": "number"}, "cx": {"type": "number"}, "cy": {"type": "number"}}}}}},
    "responses": {"200": {"description": "the depth", "content": {
        "application/x-npy": _BINARY, "image/png": _BINARY, "image/jpeg": _BINARY,
        "application/json": {"schema": {"type": "object"}}}},
        **_errors(400, 401, 406, 408, 413, 415, 422, 503)}}}

#: POST /odometry
_ODOMETRY = {"post": {
    "summary": "Camera trajectory of a video or of frames",
    "description": "A video body (video/mp4, ...) or multipart/form-data with the frames as files in "
                   "fields 'frames' (time order) and an optional field 'times' (seconds, one per "
                   "frame). The answer holds the camera-to-world poses (12 numbers each, KITTI), "
                   "the poses_kitti.txt and poses_tum.txt texts, the path length (m) and the "
                   "timestamps.",
    "requestBody": {"required": True, "content": {
        "video/mp4": _BINARY, "multipart/form-data": {"schema": {"type": "object", "properties": {
            "frames": {"type": "array", "items": {"type": "string", "format": "binary"}},
            "times": {"type": "string"}}}}}},
    "responses": {"200": {"description": "the trajectory",
                          "content": {"application/json": {"schema": {"type": "object"}}}},
                  **_errors(400, 401, 408, 413, 415, 503)}}}

#: GET /odometry/stream (a WebSocket)
_STREAM = {"get": {
    "summary": "Streaming odometry (WebSocket)",
    "description": "Upgrade to a WebSocket; send each frame as a binary message (PNG or JPEG); each "
                   "answer is JSON with new_poses, pose (the latest, 12 numbers) and path_length_m. "
                   "Send the text 'end' to get every pose and close.",
    "responses": {"101": {"description": "switching protocols"}}}}


def schema() -> dict:
    """The OpenAPI document."""
    return {
        "openapi": "3.1.0",
        "info": {"title": "undemon-serve", "version": __version__,
                 "description": "Metric depth and ego-motion (UnDEMoN) over HTTP. Every endpoint but /healthz and "
                                "/readyz needs 'Authorization: Bearer TOKEN' when the server was started with a "
                                "token."},
        "components": {"securitySchemes": {"bearer": {"type": "http", "scheme": "bearer"}}},
        "security": [{"bearer": []}],
        "paths": {
            "/depth": _DEPTH,
            "/odometry": _ODOMETRY,
            "/odometry/stream": _STREAM,
            "/healthz": {"get": {"summary": "Liveness", "security": [],
                                 "responses": {"200": {"description": "ok"}}}},
            "/readyz": {"get": {"summary": "Readiness (503 while the queue is full)", "security": [],
                                "responses": {"200": {"description": "ready"}, "503": {"description": "busy"}}}},
            "/metrics": {"get": {"summary": "Prometheus metrics", "responses": {"200": {
                "description": "text exposition", "content": {"text/plain": {"schema": {"type": "string"}}}}}}},
            "/samples": {"get": {"summary": "Names of the bundled samples",
                                 "responses": {"200": {"description": "names"}}}},
            "/samples/{name}": {"get": {"summary": "A bundled sample", "parameters": [
                {"name": "name", "in": "path", "required": True, "schema": {"type": "string"}}],
                "responses": {"200": {"description": "the file"}, **_errors(404)}}},
        },
    }


def docs_html() -> str:
    """A plain HTML page of the schema: each endpoint, its parameters, bodies and answers."""
    doc = schema()
    parts = [f"<h1>{html.escape(doc['info']['title'])} {html.escape(doc['info']['version'])}</h1>",
             f"<p>{html.escape(doc['info']['description'])}</p>",
             '<p>Machine-readable: <a href="/openapi.json">/openapi.json</a> (OpenAPI 3.1).</p>']
    for path, ops in doc["paths"].items():
        for method, op in ops.items():
            parts.append(f"<h2><code>{method.upper()} {html.escape(path)}</code>: {html.escape(op['summary'])}</h2>")
            if op.get("description"):
                parts.append(f"<p>{html.escape(op['description'])}</p>")
            params = op.get("parameters", [])
            if params:
                rows = "".join(f"<tr><td><code>{html.escape(p['name'])}</code></td><td>{p['in']}</td>"
                               f"<td>{html.escape(p.get('description', ''))}</td></tr>" for p in params)
                parts.append(f"<table><tr><th>parameter</th><th>in</th><th></th></tr>{rows}</table>")
            body = op.get("requestBody", {}).get("content", {})
            if body:
                parts.append("<p>Body: " + ", ".join(f"<code>{html.escape(t)}</code>" for t in body) + "</p>")
            codes = ", ".join(f"{c} ({html.escape(r['description'])})" for c, r in op["responses"].items())
            parts.append(f"<p>Answers: {codes}</p>")
    style = ("body{font:15px/1.4 system-ui,sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
             "code{background:#f3f3f3;padding:0 .2em}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:.2em .5em;text-align:left}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>undemon-serve API</title>"
            f"<style>{style}</style></head><body>{''.join(parts)}</body></html>")
