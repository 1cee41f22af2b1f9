"""Imports point one way: the benchmark never reaches up into the CLI or into training, and the
model-format contract lives in the torch-free core that export and runtime both import."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def _strings(path: Path) -> list[str]:
    return [n.value for n in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def test_bench_imports_point_down_and_spawn_no_cli() -> None:
    files = sorted((ROOT / "undemon" / "bench").glob("*.py"))
    assert len(files) > 5
    for path in files:
        up = [m for m in _imports(path) if m.startswith(("undemon.cli", "undemon.train"))]
        assert not up, f"{path.name} imports {up}"
        spawned = [s for s in _strings(path) if "undemon.cli" in s or "undemon-infer\"" in s]
        assert not spawned, f"{path.name} names the CLI: {spawned}"


def test_model_format_contract_is_in_the_core() -> None:
    for folder in ("export", "runtime"):
        for path in sorted((ROOT / folder).glob("*.py")):
            assert "undemon.runtime.metadata" not in _imports(path), path
    users = [p.name for p in (ROOT / "export").glob("*.py") if "undemon.model_format" in _imports(p)]
    assert {"exporter.py", "quantize.py"} <= set(users)
    assert "undemon.model_format" in _imports(ROOT / "runtime" / "bundle.py")
    core = _imports(ROOT / "undemon" / "model_format.py")
    assert not [m for m in core if m.startswith(("torch", "onnx", "undemon.runtime", "undemon.export"))], core
    # the file names are written once: nowhere else in export/ or runtime/ as a literal
    for folder in ("export", "runtime"):
        for path in sorted((ROOT / folder).glob("*.py")):
            assert "disp_int8.onnx" not in _strings(path) and "pose.onnx" not in _strings(path), path
