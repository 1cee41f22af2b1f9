"""`import undemon` and `import undemon.runtime` work with torch made unimportable."""

from __future__ import annotations

import subprocess
import sys

from torch_blocker import BLOCK_TORCH


def run_blocked(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", BLOCK_TORCH + code], capture_output=True, text=True, timeout=120)


def test_import_undemon_without_torch() -> None:
    proc = run_blocked("import undemon, undemon.errors, undemon.atomic, undemon.camera, undemon.disparity, "
                       "undemon.snippet, undemon.signals, undemon.formats.sequence, undemon.eval, "
                       "undemon.model_format, undemon.preprocess, undemon.cpu\n"
                       "assert 'torch' not in sys.modules\nprint('ok')")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"


def test_import_runtime_without_torch() -> None:
    proc = run_blocked("import undemon.runtime\nassert 'torch' not in sys.modules\n"
                       "assert 'openvino' not in sys.modules  # imported only when a session opens\nprint('ok')")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"


def test_blocker_really_blocks_torch() -> None:
    # The check above could not fail if the blocker did nothing.
    proc = run_blocked("import torch")
    assert proc.returncode != 0 and "blocked" in proc.stderr


def test_mapped_subpackages_resolve_from_a_source_checkout() -> None:
    """Python started in the repository root imports ./undemon ahead of any installed copy; the
    subpackages that pyproject.toml maps from top-level folders must still be found there."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    code = ("import importlib.util, sys\n"
            "assert sys.path[0] == ''\n"
            "for name, folder in (('undemon.runtime', 'runtime'), ('undemon.export', 'export'), "
            "('undemon.cli', 'cli'), ('undemon.models', 'models')):\n"
            "    spec = importlib.util.find_spec(name)\n"
            "    print(name, spec.origin if spec else None)\n")
    # -S: no site-packages, so no installed or editable copy can answer for the checkout
    proc = subprocess.run([sys.executable, "-S", "-c", code], cwd=root, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    for line, folder in zip(proc.stdout.splitlines(), ("runtime", "export", "cli", "models")):
        assert line.split()[1] == str(root / folder / "__init__.py"), line
