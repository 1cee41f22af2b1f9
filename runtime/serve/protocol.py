"""uvicorn's h11 protocol with a time limit on the request line and headers, and JSON for
malformed requests.

uvicorn times out idle keep-alive connections but not a client that connects and sends nothing,
or sends its headers a byte at a time: each such connection would be held for ever (up to
``--max-connections``, then every new client is refused). Here a connection that has not
delivered a complete request head within ``header_timeout_s`` of connecting (or of its last
answer) is closed. Bodies have their own limit (``undemon.runtime.serve.body.read_body``: 408).

A request h11 cannot parse (a garbage request line, a malformed header, a head over h11's 16 kB)
is answered as every other error, one line of JSON ``{"error": "malformed HTTP request: ...",
"status": 400}`` naming h11's reason, instead of uvicorn's plain text; the connection is closed.
"""

from __future__ import annotations

import asyncio
import json
import sys
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol

from undemon.runtime.serve.errors import error_body

__all__ = ["header_timeout_protocol", "malformed_request_answer"]


def header_timeout_protocol(header_timeout_s: float) -> type[asyncio.Protocol]:
    """An ``H11Protocol`` subclass (for ``uvicorn.Config(http=...)``) with that head timeout."""

    class HeaderTimeoutH11Protocol(H11Protocol):
        _head_timer: asyncio.TimerHandle | None = None

        def _waiting_for_head(self) -> bool:
            return self.cycle is None or self.cycle.response_complete

        def _arm(self) -> None:
            if self._head_timer is None and self._waiting_for_head():
                self._head_timer = self.loop.call_later(header_timeout_s, self._head_timeout)

        def _disarm(self) -> None:
            if self._head_timer is not None:
                self._head_timer.cancel()
                self._head_timer = None

        def _head_timeout(self) -> None:
            self._head_timer = None
            if self.transport.get_protocol() is not self or self.transport.is_closing():
                return  # upgraded to a WebSocket, or gone
            if self._waiting_for_head():
                self.transport.close()

        def connection_made(self, transport: Any) -> None:
            super().connection_made(transport)
            self._arm()

        def data_received(self, data: bytes) -> None:
            super().data_received(data)
            if self._waiting_for_head():
                self._arm()
            else:
                self._disarm()

        def on_response_complete(self) -> None:
            super().on_response_complete()
            self._disarm()  # idle now: uvicorn's keep-alive timeout takes over

        def connection_lost(self, exc: Exception | None) -> None:
            self._disarm()
            super().connection_lost(exc)

        def send_400_response(self, msg: str) -> None:
            """uvicorn calls this inside its ``except h11.RemoteProtocolError``: the reason is there."""
            self._disarm()
            self.transport.write(malformed_request_answer(self.conn, sys.exception(), msg))
            self.transport.close()

    return HeaderTimeoutH11Protocol


def malformed_request_answer(conn: h11.Connection, exc: BaseException | None, fallback: str) -> bytes:
    """The bytes of a 400 answer on ``conn`` for h11's parse error ``exc``: one line of JSON
    (``error_body``), ``Connection: close``."""
    reason = str(exc).strip() if isinstance(exc, h11.RemoteProtocolError) and str(exc).strip() else fallback
    body = json.dumps(error_body(400, f"malformed HTTP request: {reason}"), separators=(",", ":")).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
               (b"connection", b"close")]
    out = conn.send(h11.Response(status_code=400, headers=headers, reason=b"Bad Request"))
    return (out or b"") + (conn.send(h11.Data(data=body)) or b"") + (conn.send(h11.EndOfMessage()) or b"")
