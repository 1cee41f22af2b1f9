"""Where OpenVINO keeps the networks it has compiled, so that the next load of the same file skips
the compile (about 0.3 s of a model's load on 2 cores: ``benchmarks/compile-cache-2026-12-25/``).

``$UNDEMON_CACHE_DIR`` when set (set and empty: no cache), else ``$XDG_CACHE_HOME/undemon/openvino``
(``~/.cache/undemon/openvino``). OpenVINO keys each entry by the network, the compile settings and
its own version, so a changed file, precision or thread count compiles anew; a folder that cannot
be made or written is no cache, not an error.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CACHE_ENV", "compile_cache_dir"]

#: the environment variable that names the cache folder ("" turns the cache off)
CACHE_ENV = "UNDEMON_CACHE_DIR"


def compile_cache_dir() -> Path | None:
    """The cache folder (made if missing), or None for no cache."""
    value = os.environ.get(CACHE_ENV)
    if value is not None and not value.strip():
        return None
    try:
        folder = Path(value).expanduser() if value is not None else \
            Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "undemon" / "openvino"
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, RuntimeError, KeyError):  # no home folder, or a folder that cannot be made
        return None
    return folder if os.access(folder, os.W_OK) else None
