"""Shared helpers for the ``key: numbers`` text files of KITTI (private)."""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from undemon.errors import BadInputError

__all__ = ["read_text", "parse_key_values", "floats", "format_numbers", "check_matrix"]


def read_text(path: str | os.PathLike[str], what: str) -> str:
    """The text of ``path``; BadInputError naming the file when it is missing or not UTF-8."""
    p = Path(path)
    if not p.is_file():
        raise BadInputError(f"{p}: {what} file not found")
    try:
        return p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"{p}: cannot read {what} file ({exc})") from None


def parse_key_values(path: str | os.PathLike[str], what: str,
                     text_keys: Iterable[str] = ("calib_time",)) -> dict[str, np.ndarray]:
    """Parse ``key: v1 v2 ...`` lines into float64 vectors; keys in ``text_keys`` are skipped."""
    skip = set(text_keys)
    out: dict[str, np.ndarray] = {}
    for lineno, line in enumerate(read_text(path, what).splitlines(), start=1):
        line = line.strip()
        if not line:
            continue
        key, sep, rest = line.partition(":")
        key = key.strip()
        if not sep or not key:
            raise BadInputError(f"{path}: line {lineno}: expected 'key: numbers', got {line[:40]!r}")
        if key in skip:
            continue
        out[key] = floats(rest.split(), path, f"line {lineno} ({key})")
    return out


def floats(tokens: list[str], path: str | os.PathLike[str], where: str) -> np.ndarray:
    """``tokens`` as a float64 vector; BadInputError naming ``path`` and ``where`` otherwise."""
    try:
        values = np.array([float(t) for t in tokens], dtype=np.float64)
    except ValueError:
        bad = next(t for t in tokens if not _is_float(t))
        raise BadInputError(f"{path}: {where}: not a number: {bad[:30]!r}") from None
    if not np.all(np.isfinite(values)):
        raise BadInputError(f"{path}: {where}: non-finite number")
    return values


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def format_numbers(values: np.ndarray, spec: str = "%.12e") -> str:
    """Space-separated numbers of ``values`` (any shape, row-major)."""
    return " ".join(spec % float(v) for v in np.asarray(values, dtype=np.float64).ravel())


def check_matrix(value: object, shape: tuple[int, ...], name: str, source: str = "") -> np.ndarray:
    """``value`` as a finite float64 array of ``shape``; BadInputError otherwise."""
    prefix = f"{source}: " if source else ""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise BadInputError(f"{prefix}{name} is not numeric") from None
    if arr.shape != shape:
        raise BadInputError(f"{prefix}{name} has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise BadInputError(f"{prefix}{name} has non-finite values")
    return arr
