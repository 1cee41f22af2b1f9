"""HTTP errors as one-line JSON: ``{"error": "...", "status": 400}``."""

from __future__ import annotations

from undemon.errors import BadInputError, ModelError, first_line

__all__ = ["HttpError", "ClientGone", "status_of", "error_body"]


class HttpError(Exception):
    """An answer with ``status`` and a one-line message; ``headers`` go with it (Retry-After)."""

    def __init__(self, status: int, message: str, headers: dict[str, str] | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.headers = headers or {}


class ClientGone(Exception):
    """The client disconnected before its request was read (nothing can be answered)."""


def status_of(exc: BaseException) -> int:
    """The status for a library error: a bad model at run time 500, any other bad input 400."""
    if isinstance(exc, ModelError):
        return 500
    if isinstance(exc, BadInputError):
        return 400
    return 500


def error_body(status: int, message: str) -> dict:
    """The JSON body: the message folded into one line (at most 300 characters)."""
    return {"error": first_line(" ".join(message.split()), 300) or "error", "status": status}
