"""Settings of the HTTP service: limits, queue, workers, security (no framework imports here)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from undemon.odometry_methods import DEFAULT as DEFAULT_METHOD

__all__ = ["ServeConfig", "TOKEN_ENV", "default_workers"]

#: environment variable holding the bearer token (``--token`` wins)
TOKEN_ENV = "UNDEMON_SERVE_TOKEN"


def default_workers(cores: int | None = None) -> int:
    """Inference workers: one per core (each runs its networks on one thread)."""
    return max(1, cores if cores is not None else (os.cpu_count() or 1))


@dataclass(frozen=True)
class ServeConfig:
    """What the app needs to know; every limit bounds memory or time per request.

    Attributes:
        model: model folder (None: the bundled model).
        backend, precision: as ``undemon-infer --backend/--precision``.
        workers: inference workers (each owns one loaded ``Model``: backends run one request at a time).
        threads: inference threads per worker (None: cores // workers, at least 1).
        queue_size: requests that may wait for a free worker; one more is answered 503 + Retry-After.
        max_upload_bytes: larger bodies are refused with 413 (from Content-Length, before reading).
        max_pixels: larger images are refused with 413 from their header (a decompression bomb).
        max_frames: most frames of one odometry request.
        read_timeout_s: the whole body must arrive within this (else 408).
        token: bearer token every endpoint but the health checks and the static page requires.
        cors_origins: origins allowed by CORS (empty: CORS off).
        mirror_average, both_directions: test-time averaging, as ``undemon-infer --mirror-average
            --both-directions`` (``undemon.runtime.api.Model.load``).
        centre_principal_point: the pose network's frames centred, as ``undemon-infer odometry
            --centre-principal-point``.
        odometry_method: how odometry steps are measured, as ``undemon-infer odometry --method``
            (``undemon.odometry_methods``).
    """

    model: Path | None = None
    backend: str = "auto"
    precision: str = "auto"
    workers: int = field(default_factory=default_workers)
    threads: int | None = None
    queue_size: int = 16
    max_upload_bytes: int = 32 * 1024 * 1024
    max_pixels: int = 16_000_000
    max_frames: int = 2000
    read_timeout_s: float = 30.0
    token: str | None = None
    cors_origins: tuple[str, ...] = ()
    mirror_average: bool = False
    both_directions: bool = False
    centre_principal_point: bool = False
    odometry_method: str = DEFAULT_METHOD

    @property
    def worker_threads(self) -> int:
        """Inference threads per worker."""
        if self.threads is not None:
            return self.threads
        return max(1, (os.cpu_count() or 1) // max(1, self.workers))
