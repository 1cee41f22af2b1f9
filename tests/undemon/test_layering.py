"""Imports point one way: every module imports only from lower floors (``FLOORS``: the core, the
method's parts and metrics, the losses, training and the runtime, export and the service, the
benchmark, the CLI); the benchmark spawns no CLI command; the model-format contract lives in the
torch-free core that export and runtime both import."""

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


#: The floors, lowest first: a module imports only from lower floors (and from its own package);
#: the torch-free core (floor 0) is one package for this rule. The benchmark sits above what it
#: measures, the CLI above everything.
FLOORS: tuple[tuple[str, ...], ...] = (
    ("undemon", "undemon.formats", "undemon.splits", "undemon.models"),  # the core: contracts, formats
    ("undemon.geometry", "undemon.nets", "undemon.data", "undemon.eval"),  # the method's parts, the metrics
    ("undemon.losses",),
    ("undemon.train", "undemon.runtime"),  # training (torch) and the runtime (no torch), apart
    ("undemon.export", "undemon.runtime.serve"),  # checkpoint -> ONNX; the HTTP service over the runtime
    ("undemon.bench",),  # measures the runtime and the export
    ("undemon.cli",),
)
#: source folder -> the package it holds (pyproject.toml's package-dir)
FOLDERS = {"undemon": "undemon", "export": "undemon.export", "runtime": "undemon.runtime", "cli": "undemon.cli",
           "models": "undemon.models", "bench": "undemon.bench"}


def _unit(module: str) -> str | None:
    """The layering unit of a module name: its most specific entry in FLOORS (a core module is
    "undemon"); None for other libraries."""
    if module != "undemon" and not module.startswith("undemon."):
        return None
    units = [u for floor in FLOORS for u in floor if module == u or module.startswith(u + ".")]
    return max(units, key=len)


def _floor(unit: str) -> int:
    return next(i for i, floor in enumerate(FLOORS) if unit in floor)


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT)
    parts = [FOLDERS[rel.parts[0]], *rel.parts[1:-1]] + ([] if rel.stem == "__init__" else [rel.stem])
    return ".".join(parts)


def _imported_modules(tree: ast.AST) -> set[str]:
    """Every module an AST imports, at any depth (lazy imports in functions too); ``from undemon
    import x`` counts as ``undemon.x``."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            if node.module == "undemon":
                names |= {f"undemon.{a.name}" for a in node.names}
    return names


def upward_imports(module: str, tree: ast.AST) -> list[str]:
    """The imports of ``module`` that reach its own floor (another package there) or a higher one."""
    own = _unit(module)
    assert own is not None, module
    bad = []
    for name in sorted(_imported_modules(tree)):
        unit = _unit(name)
        if unit is None or unit == own:
            continue  # another library, or the same package (a parent package obeys the floors too)
        if _floor(unit) > _floor(own) or (_floor(unit) == _floor(own) and _floor(own) > 0):
            bad.append(f"{name} (floor {_floor(unit)})")
    return bad


def _sources() -> list[Path]:
    files = [p for folder in FOLDERS for p in sorted((ROOT / folder).rglob("*.py"))]
    assert len(files) > 100
    return files


def test_every_import_points_to_a_lower_floor() -> None:
    wrong = {}
    for path in _sources():
        module = _module_name(path)
        bad = upward_imports(module, ast.parse(path.read_text(encoding="utf-8")))
        if bad:
            wrong[f"{module} (floor {_floor(_unit(module))})"] = bad
    assert not wrong, wrong


def test_the_floor_check_catches_an_upward_import() -> None:
    """The control: imports that point up or across a floor are found, lazy ones too."""
    lazy = ast.parse("def f():\n    from undemon.cli.infer import main\n")
    assert upward_imports("undemon.runtime.depth", lazy) == ["undemon.cli.infer (floor 6)"]
    assert upward_imports("undemon.runtime.depth", ast.parse("import undemon.train.trainer")) == \
        ["undemon.train.trainer (floor 3)"]  # across: training and runtime stay apart
    assert upward_imports("undemon.eval.plots", ast.parse("from undemon import bench")) == ["undemon.bench (floor 5)"]
    assert upward_imports("undemon.runtime.serve.app", ast.parse("from undemon.runtime.bundle import X")) == []
    assert upward_imports("undemon.bench.stages", ast.parse("from undemon.runtime.image import read_image")) == []
    assert upward_imports("undemon.bench.stages", ast.parse("import undemon.cli.common")) == \
        ["undemon.cli.common (floor 6)"]
    assert _module_name(ROOT / "bench" / "stages.py") == "undemon.bench.stages"  # bench/ is undemon.bench
    assert upward_imports("undemon.errors", ast.parse("import undemon.atomic, numpy")) == []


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
