"""Load a benchmark's Python file as a module: the benchmark folders are not packages, and a probe
uses the sweep of the probe beside it (``probe_beside``) or a helper file of its own folder.

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/
    from probe_modules import load_module, probe_beside
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

__all__ = ["load_module", "probe_beside"]

BENCHMARKS = Path(__file__).resolve().parent


def load_module(path: Path, name: str) -> ModuleType:
    """The Python file ``path``, run as the module ``name``."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def probe_beside(folder: str) -> ModuleType:
    """The probe.py of benchmarks/FOLDER, loaded as a module."""
    return load_module(BENCHMARKS / folder / "probe.py", f"{folder}.probe")
