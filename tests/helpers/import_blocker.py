"""Make packages unimportable in a child process, and in every process that child starts.

``blocking_env(tmp, "torch", "onnx")`` returns an environment whose ``PYTHONPATH`` starts with a
folder holding a ``sitecustomize.py`` that installs the blocker: a subprocess started with it (and
its own subprocesses, which inherit the environment) cannot import those packages.
(tests/conftest.py puts this folder on sys.path.)
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["block_source", "blocking_env"]


def block_source(*names: str) -> str:
    """Python source that makes ``names`` (and their submodules) unimportable."""
    return f"""
import sys
class _UndemonTestBlocker:
    names = {tuple(names)!r}
    def find_spec(self, name, path=None, target=None):
        if any(name == n or name.startswith(n + ".") for n in self.names):
            # what an install without the package raises (with the blocker's mark: "blocked")
            raise ModuleNotFoundError(f"No module named {{name!r}} (blocked in this test)", name=name)
        return None
sys.meta_path.insert(0, _UndemonTestBlocker())
"""


def blocking_env(folder: Path, *names: str) -> dict[str, str]:
    """``os.environ`` plus a ``PYTHONPATH`` whose ``sitecustomize`` blocks ``names``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "sitecustomize.py").write_text(block_source(*names), encoding="utf-8")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(folder), *filter(None, [env.get("PYTHONPATH")])])
    return env
