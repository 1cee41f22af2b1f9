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
                       "undemon.model_format, undemon.preprocess\n"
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
