"""Bearer-token check (ASGI middleware) for every endpoint but the health checks and the static page."""

from __future__ import annotations

import hmac
import json
from typing import Any

__all__ = ["TokenMiddleware", "PUBLIC_PATHS", "is_public"]

#: paths open without the token: the health checks, and the page, its script and the API docs
#: page (static files that hold no data; the page sends the token with every call it makes)
PUBLIC_PATHS = ("/healthz", "/readyz", "/", "/docs", "/favicon.ico")


def is_public(path: str) -> bool:
    return path in PUBLIC_PATHS or path.startswith("/static/")


class TokenMiddleware:
    """Answers 401 (HTTP) or closes with 1008 (WebSocket) unless ``Authorization: Bearer <token>``."""

    def __init__(self, app: Any, token: str) -> None:
        self.app = app
        self.token = token.encode()

    def _ok(self, scope: dict) -> bool:
        for name, value in scope.get("headers", []):
            if name == b"authorization":
                scheme, _, given = value.partition(b" ")
                return scheme.lower() == b"bearer" and hmac.compare_digest(given.strip(), self.token)
        return False

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket") or is_public(scope["path"]) or self._ok(scope):
            await self.app(scope, receive, send)
            return
        if scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008, "reason": "a bearer token is required"})
            return
        body = json.dumps({"error": "a bearer token is required (Authorization: Bearer TOKEN)",
                           "status": 401}).encode()
        await send({"type": "http.response.start", "status": 401,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                                (b"www-authenticate", b'Bearer realm="undemon"')]})
        await send({"type": "http.response.body", "body": body})
