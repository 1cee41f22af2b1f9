"""Imports point one way: the import contracts of pyproject.toml ([tool.importlinter]: the layers,
lowest first the core, the method's parts and the metrics, the losses, training and the runtime
apart, the export, the benchmark, the CLI; the server above the rest of the runtime; the runtime
without metric code or torch) hold, checked by import-linter over the package as installed; the
benchmark spawns no CLI command; the model-format contract lives in the torch-free core that
export and runtime both import."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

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


#: source folder -> the package it holds (pyproject.toml's package-dir)
FOLDERS = {"undemon": "undemon", "export": "undemon.export", "runtime": "undemon.runtime", "cli": "undemon.cli",
           "models": "undemon.models", "bench": "undemon.bench"}


def _installed_layout(dest: Path) -> Path:
    """The package's Python files laid out as installed (``runtime/`` as ``undemon/runtime/``, ...)
    under ``dest``, with pyproject.toml beside them: what import-linter reads."""
    for folder, package in FOLDERS.items():
        target = dest.joinpath(*package.split("."))
        for path in (ROOT / folder).rglob("*.py"):
            if "__pycache__" in path.parts:
                continue
            out = target / path.relative_to(ROOT / folder)
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, out)
    shutil.copyfile(ROOT / "pyproject.toml", dest / "pyproject.toml")
    return dest


def _lint_imports(tree: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command; "
                           "sys.exit(lint_imports_command())"], cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)},
                          capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("importlinter")
    return _installed_layout(tmp_path_factory.mktemp("installed"))


def test_the_import_contracts_hold(tree: Path) -> None:
    """pyproject.toml's [tool.importlinter] contracts: the layers, the server above the runtime, a
    runtime without metric code or torch, a torch-free core."""
    res = _lint_imports(tree)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Contracts: 4 kept, 0 broken." in res.stdout, res.stdout


def test_the_contracts_catch_an_upward_and_a_sideways_import(tree: Path, tmp_path: Path) -> None:
    """The control: a lazy import of the CLI in the runtime, of the metrics in the runtime and of a
    new runtime module no layer names each break a contract."""
    cases = {"runtime/depth.py": "\ndef _up():\n    from undemon.cli.infer import main\n",
             "runtime/sinks.py": "\ndef _sideways():\n    from undemon.eval.depth_metrics import d1_all\n",
             "runtime/unlisted.py": "X = 1\n"}
    for rel, code in cases.items():
        copy = shutil.copytree(tree, tmp_path / rel.replace("/", "_"))
        target = copy / "undemon" / rel
        target.write_text((target.read_text() if target.exists() else "") + code)
        res = _lint_imports(copy)
        out = res.stdout + res.stderr
        assert res.returncode != 0, (rel, out[-2000:])
        assert "BROKEN" in out or "undemon.runtime.unlisted" in out, (rel, out[-2000:])


_CYCLES = """
import sys
import grimp

graph = grimp.build_graph("undemon")
index, low, stack, on, found = {}, {}, [], set(), []
sys.setrecursionlimit(20000)


def visit(v):  # Tarjan's strongly connected components
    index[v] = low[v] = len(index)
    stack.append(v)
    on.add(v)
    for w in graph.find_modules_directly_imported_by(v):
        if w not in index:
            visit(w)
            low[v] = min(low[v], low[w])
        elif w in on:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        component = []
        while True:
            w = stack.pop()
            on.discard(w)
            component.append(w)
            if w == v:
                break
        if len(component) > 1:
            found.append(sorted(component))


for module in sorted(graph.modules):
    if module not in index:
        visit(module)
print(found)
"""


def _cycles(tree: Path) -> list[list[str]]:
    res = subprocess.run([sys.executable, "-c", _CYCLES], cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)},
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return ast.literal_eval(res.stdout.strip())


def test_no_module_imports_itself_round_a_circle(tree: Path, tmp_path: Path) -> None:
    """No circle of imports (lazy ones too), found as the strongly connected components of
    import-linter's graph (grimp); the control: a lazy import back from a module it imports is one."""
    assert _cycles(tree) == []
    copy = shutil.copytree(tree, tmp_path / "circle")
    target = copy / "undemon" / "runtime" / "sinks.py"
    target.write_text(target.read_text() + "\ndef _back():\n    from undemon.runtime import job\n")
    assert ["undemon.runtime.job", "undemon.runtime.sinks"] in _cycles(copy)


def test_bench_imports_point_down_and_spawn_no_cli() -> None:
    files = sorted((ROOT / "bench").glob("*.py"))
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
