"""Metrics as JSON (torch-free): NaN and inf become ``null``, numpy scalars plain numbers."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from undemon.atomic import atomic_write_text

__all__ = ["jsonable", "write_json"]


def jsonable(value: Any) -> Any:
    """``value`` with NaN / inf -> None and numpy scalars -> Python numbers, recursively (dicts, lists, tuples)."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """Write ``jsonable(payload)`` to ``path`` (indented, strict JSON), atomically."""
    atomic_write_text(path, json.dumps(jsonable(payload), indent=2, allow_nan=False) + "\n")
