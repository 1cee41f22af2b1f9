"""The app for any ASGI server, configured from the environment:

    uvicorn --factory undemon.runtime.serve.asgi:app --host 127.0.0.1 --port 8000
    gunicorn -k uvicorn.workers.UvicornWorker 'undemon.runtime.serve.asgi:app()'

``UNDEMON_MODEL`` (model folder; unset: the bundled model), ``UNDEMON_BACKEND``,
``UNDEMON_PRECISION``, ``UNDEMON_SERVE_WORKERS``, ``UNDEMON_SERVE_THREADS``,
``UNDEMON_SERVE_QUEUE``, ``UNDEMON_SERVE_TOKEN``, ``UNDEMON_SERVE_CORS`` (origins, comma-separated),
``UNDEMON_SERVE_MIRROR_AVERAGE``, ``UNDEMON_SERVE_BOTH_DIRECTIONS`` and
``UNDEMON_SERVE_CENTRE_PRINCIPAL_POINT`` (1 / 0), ``UNDEMON_SERVE_ODOMETRY_METHOD`` (auto, network,
geometric).
``undemon-serve`` is the same app under uvicorn with these as options.
"""

from __future__ import annotations

import os
from pathlib import Path

from undemon.errors import BadInputError
from undemon.odometry_methods import CHOICES as METHOD_CHOICES
from undemon.odometry_methods import DEFAULT as DEFAULT_METHOD
from undemon.runtime.serve.config import TOKEN_ENV, ServeConfig, default_workers

__all__ = ["app", "config_from_env"]


def _int(name: str, default: int | None) -> int | None:
    value = os.environ.get(name, "").strip()
    if not value:
        return default
    try:
        number = int(value)
    except ValueError:
        raise BadInputError(f"{name}={value!r} is not a whole number") from None
    if number < 0:
        raise BadInputError(f"{name}={value!r} must be >= 0")
    return number


def _method(name: str) -> str:
    value = os.environ.get(name, "").strip() or DEFAULT_METHOD
    if value not in METHOD_CHOICES:
        raise BadInputError(f"{name}={value!r} must be one of {', '.join(METHOD_CHOICES)}")
    return value


def _flag(name: str) -> bool:
    value = os.environ.get(name, "").strip().lower()
    if value not in ("", "0", "1", "false", "true", "no", "yes"):
        raise BadInputError(f"{name}={value!r}: give 1 or 0")
    return value in ("1", "true", "yes")


def config_from_env() -> ServeConfig:
    """The ``ServeConfig`` the environment variables above describe."""
    model = os.environ.get("UNDEMON_MODEL", "").strip()
    cors = tuple(o.strip() for o in os.environ.get("UNDEMON_SERVE_CORS", "").split(",") if o.strip())
    return ServeConfig(model=Path(model) if model else None, backend=os.environ.get("UNDEMON_BACKEND", "auto"),
                       precision=os.environ.get("UNDEMON_PRECISION", "auto"),
                       workers=_int("UNDEMON_SERVE_WORKERS", None) or default_workers(),
                       threads=_int("UNDEMON_SERVE_THREADS", None), queue_size=_int("UNDEMON_SERVE_QUEUE", 16),
                       token=os.environ.get(TOKEN_ENV, "").strip() or None, cors_origins=cors,
                       mirror_average=_flag("UNDEMON_SERVE_MIRROR_AVERAGE"),
                       both_directions=_flag("UNDEMON_SERVE_BOTH_DIRECTIONS"),
                       centre_principal_point=_flag("UNDEMON_SERVE_CENTRE_PRINCIPAL_POINT"),
                       odometry_method=_method("UNDEMON_SERVE_ODOMETRY_METHOD"))


def app():  # noqa: ANN201 - starlette.Starlette
    """Build the app (models loaded now) from ``config_from_env()``."""
    from undemon.runtime.serve import create_app

    return create_app(config_from_env())
