"""Every ``--backend`` takes the runtime's one list of backends, and the runtime's model loader
accepts each of them (the bundled model, on each backend that is installed)."""

from __future__ import annotations

import subprocess
import sys

import click
import pytest

import undemon.runtime as ud
from undemon.backend_names import AUTO, BACKENDS, CHOICES
from undemon.cli.bench import main as bench_main
from undemon.cli.infer import main as infer_main
from undemon.cli.serve import main as serve_main
from undemon.runtime.backends import BACKENDS as RUNTIME_BACKENDS
from undemon.runtime.backends import openvino_available


def _backend_choices(command: click.Command) -> tuple[str, ...]:
    (option,) = [p for p in command.params if p.name == "backend"]
    assert isinstance(option.type, click.Choice)
    return tuple(option.type.choices)


@pytest.mark.parametrize("name, command", [("undemon-infer depth", infer_main.commands["depth"]),
                                           ("undemon-infer odometry", infer_main.commands["odometry"]),
                                           ("undemon-serve", serve_main), ("undemon-bench", bench_main)])
def test_every_backend_option_takes_the_runtime_backends(name: str, command: click.Command) -> None:
    assert _backend_choices(command) == CHOICES, name
    assert CHOICES == (AUTO, *RUNTIME_BACKENDS)


@pytest.mark.parametrize("backend", CHOICES)
def test_the_model_loader_accepts_every_backend_choice(backend: str) -> None:
    if backend == "openvino" and not openvino_available():
        pytest.skip("openvino is not installed")
    model = ud.Model.load(backend=backend, threads=1)
    ran_on = model.describe().split(",", 1)[0]
    if backend == AUTO:
        assert ran_on in {f"backend: {b}" for b in BACKENDS}
    else:
        assert ran_on == f"backend: {backend}"


@pytest.mark.parametrize("module", ["undemon.cli.infer", "undemon.cli.serve"])
def test_the_backend_names_do_not_load_the_runtime_for_help(module: str) -> None:
    """``undemon-infer --help`` and ``undemon-serve --help`` name the backends without importing
    ``undemon.runtime`` (numpy, OpenCV, onnxruntime)."""
    code = f"import sys, {module}; print(sorted(m for m in sys.modules if m.startswith('undemon.runtime')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]"
