"""``undemon-serve``: depth and odometry over HTTP (an ASGI app; needs the ``serve`` extra).

``create_app(ServeConfig(...))`` builds the Starlette app; any ASGI server runs it (``undemon-serve``
runs uvicorn). The models are loaded once, at ``create_app``; inference goes through
``undemon.runtime.api.Model`` (the CLI's code path: the same answers as ``undemon-infer``).
"""

from __future__ import annotations

from undemon.runtime.serve.config import ServeConfig

__all__ = ["ServeConfig", "create_app"]


def create_app(config: ServeConfig, models: list | None = None):  # noqa: ANN201 - starlette.Starlette
    """The ASGI app for ``config`` (``models``: ``Model`` instances already loaded, one per worker)."""
    from undemon.runtime.serve.app import build_app

    return build_app(config, models)
