"""The wheel ships the bundled model and its README, never the evaluation outputs beside them.

Builds the wheel (setuptools' PEP 517 backend, no isolation: a few seconds) from a copy of the
package folders, with an ``undemon.egg-info/SOURCES.txt`` left over from an earlier build that
lists every file under ``models/`` (setuptools' default ``include-package-data`` ships what such a
list names).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_FOLDERS = ("undemon", "export", "runtime", "cli", "bench", "models")
MODEL_FILES = {
    "undemon/models/__init__.py",
    "undemon/models/README.md",
    "undemon/models/default/disp.onnx",
    "undemon/models/default/disp_int8.onnx",
    "undemon/models/default/pose.onnx",
    "undemon/models/default/model.json",
}


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    """Names in a wheel built from a copy of the source tree with a stale SOURCES.txt."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    for name in PACKAGE_FOLDERS:
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    stale = [p.relative_to(src).as_posix() for p in sorted((src / "models").rglob("*")) if p.is_file()]
    assert any("eval" in name for name in stale), "models/ holds no evaluation outputs to leave out"
    (src / "undemon.egg-info").mkdir()
    (src / "undemon.egg-info" / "SOURCES.txt").write_text("\n".join(stale) + "\n")
    out = tmp_path_factory.mktemp("wheel")
    code = "import sys; from setuptools import build_meta; build_meta.build_wheel(sys.argv[1])"
    subprocess.run([sys.executable, "-c", code, str(out)], cwd=src, check=True, capture_output=True, timeout=120)
    (wheel,) = out.glob("*.whl")
    with zipfile.ZipFile(wheel) as archive:
        return archive.namelist()


def test_models_ship_only_the_bundled_model(wheel_names: list[str]) -> None:
    shipped = {name for name in wheel_names if name.startswith("undemon/models/")}
    assert shipped == MODEL_FILES


def test_no_evaluation_output_in_the_wheel(wheel_names: list[str]) -> None:
    outputs = [name for name in wheel_names if "eval_" in name or name.endswith("_eval") or "_eval/" in name]
    assert outputs == []
    # what else ships beside the code: the split lists and the server's page, which the code reads
    data = {name.split("/")[1] for name in wheel_names if name.startswith("undemon/") and not name.endswith(".py")}
    assert data == {"models", "splits", "runtime"}
    for needed in ("undemon/splits/test_files_eigen.txt", "undemon/splits/eigen_zhou/train_files.txt",
                   "undemon/runtime/serve/static/index.html", "undemon/runtime/serve/static/viewer.js"):
        assert needed in wheel_names
