"""The concepts written once, each tested where it lives and where it is used:
the target-first snippet order, SIGTERM as KeyboardInterrupt, the first line of an exception."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from undemon.errors import FIRST_LINE_LIMIT, first_line
from undemon.signals import interrupt_on_signals
from undemon.snippet import source_indices, target_first_order, target_index


@pytest.mark.parametrize("n, target, order", [(2, 0, [0, 1]), (3, 1, [1, 0, 2]), (5, 2, [2, 0, 1, 3, 4])])
def test_snippet_order(n: int, target: int, order: list[int]) -> None:
    assert target_index(n) == target and target_first_order(n) == order
    assert source_indices(n) == [i for i in order[1:]] == sorted(order[1:])
    assert target_first_order(3, target=0) == [0, 1, 2]  # a model's metadata may name its own target
    with pytest.raises(ValueError):
        target_index(0)


def test_the_pose_inputs_are_stacked_in_that_order() -> None:
    """The export check, the int8 calibration set and the runtime all stack frames with one
    function, in the one order, channels first or last."""
    import ast
    from pathlib import Path

    from undemon.runtime.motion import stack_pose_input

    frames = [np.full((3, 2, 2), i, np.float32) for i in range(5)]
    stacked = stack_pose_input(frames, target_index(5))
    assert stacked.shape == (1, 15, 2, 2)
    assert [int(stacked[0, 3 * k, 0, 0]) for k in range(5)] == target_first_order(5)
    last = stack_pose_input([f.transpose(1, 2, 0) for f in frames], target_index(5), channels_last=True)
    np.testing.assert_array_equal(last, stacked.transpose(0, 2, 3, 1))
    root = Path(__file__).resolve().parents[2]
    for folder in ("runtime", "export"):
        for path in sorted((root / folder).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            callers = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
            if "target_first_order" in callers:
                assert path.name == "motion.py", f"{path} orders a pose input itself"


def test_sigterm_raises_keyboard_interrupt_inside_and_handlers_come_back() -> None:
    before = signal.getsignal(signal.SIGTERM)
    received: list[int] = []
    with pytest.raises(KeyboardInterrupt):
        with interrupt_on_signals(received):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # the handler runs between bytecodes of the main thread
                pass
    assert received == [signal.SIGTERM]
    assert signal.getsignal(signal.SIGTERM) == before


def test_a_handler_someone_installed_is_left_alone() -> None:
    seen: list[int] = []
    previous = signal.signal(signal.SIGTERM, lambda s, _f: seen.append(s))
    try:
        with interrupt_on_signals():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):
                pass
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_the_runtime_and_the_cli_use_the_same_signal_helper() -> None:
    from undemon.cli import common
    from undemon.runtime import pipeline

    assert common.interrupt_on_signals is interrupt_on_signals
    assert pipeline.interrupt_on_signals is interrupt_on_signals


def test_first_line() -> None:
    assert first_line(ValueError("\n  bad thing  \nsecond line")) == "bad thing"
    assert first_line(RuntimeError("")) == "RuntimeError"
    long = first_line(OSError("x" * 500))
    assert len(long) == FIRST_LINE_LIMIT and long.endswith("...")
    assert first_line("a" * 10, limit=8) == "aaaaa..."


def test_first_line_skips_source_locations() -> None:
    """OpenVINO's reading error of a truncated ONNX file, as it prints it: the location lines go,
    the line that introduces the detail keeps it."""
    text = ("Exception from src/inference/src/cpp/core.cpp:84:\nCheck 'm_model->ParseFromIstream(&model_file)' "
            "failed at src/frontends/onnx/frontend/src/core/graph_iterator_proto.cpp:561:\nFrontEnd API failed "
            "with GeneralFailure:\nModel can't be parsed\n\n")
    assert first_line(RuntimeError(text)) == "FrontEnd API failed with GeneralFailure: Model can't be parsed"
    assert first_line("Exception from src/a.cpp:1:") == "Exception from src/a.cpp:1:"  # nothing else to say


def test_every_session_quotes_library_errors_through_first_line() -> None:
    """No module keeps its own copy (backends had _first_line)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    for folder in ("undemon", "runtime", "export", "cli"):
        for path in sorted((root / folder).rglob("*.py")):
            names = {n.name for n in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
                     if isinstance(n, ast.FunctionDef)}
            if path != root / "undemon" / "errors.py":
                assert not names & {"first_line", "_first_line"}, path


def test_model_and_checkpoint_errors_quote_one_truncated_line(tmp_path) -> None:
    """The onnxruntime session quotes its loader's message through first_line (limit 200)."""
    from undemon.errors import ModelError
    from undemon.runtime.session import open_session

    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"\x08\x01" + b"not a model " * 300)
    with pytest.raises(ModelError) as info:
        open_session(bad, threads=1)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{bad}: not a readable ONNX model")
    assert len(message) <= len(f"{bad}: not a readable ONNX model (truncated or another format): ") + FIRST_LINE_LIMIT


def test_one_step_length_correlation() -> None:
    """The pose probe's correlation is the evaluation's: NaN for constant steps (the probe said 0),
    and the same r as Pearson's formula otherwise."""
    pytest.importorskip("torch")
    from benchmark_scripts import load_benchmark

    from undemon.eval.pose_metrics import length_correlation, step_correlation

    pearson = load_benchmark("pose_probe").pearson

    steps = np.array([1.0, 1.2, 0.9, 1.5, 1.1])
    other = np.array([0.5, 0.7, 0.3, 0.9, 0.6])
    a, b = steps - steps.mean(), other - other.mean()
    r = (a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum())
    assert pearson(steps, other) == pytest.approx(r, abs=1e-12) == length_correlation(steps, other)
    constant = np.full(5, 1.3)
    assert np.isnan(pearson(constant, steps)) and np.isnan(pearson(steps, constant))

    def drive(step_lengths: np.ndarray) -> np.ndarray:  # straight ahead along z
        poses = np.tile(np.eye(4), (len(step_lengths) + 1, 1, 1))
        poses[:, 2, 3] = np.concatenate([[0.0], np.cumsum(step_lengths)])
        return poses

    assert step_correlation(drive(steps), drive(other)) == pytest.approx(r, abs=1e-12)
    assert np.isnan(step_correlation(drive(steps), drive(constant)))


def test_one_image_reader(tmp_path) -> None:
    """The training data, the runtime and the data checks read images through formats.image: the
    same pixels (a gray 16-bit PNG too) and the same one-line errors."""
    import ast
    from pathlib import Path

    import cv2

    pytest.importorskip("torch")
    from undemon.data.snippets import read_rgb
    from undemon.errors import BadInputError
    from undemon.formats.image import image_size, read_image
    from undemon.preprocess import to_rgb8
    from undemon.runtime import image as runtime_image

    assert runtime_image.read_image is read_image
    gray16 = (np.arange(12 * 20, dtype=np.uint16).reshape(12, 20) * 271).astype(np.uint16)
    cv2.imwrite(str(tmp_path / "g.png"), gray16)
    np.testing.assert_array_equal(read_rgb(tmp_path / "g.png"), to_rgb8(read_image(tmp_path / "g.png")))
    assert read_rgb(tmp_path / "g.png").shape == (12, 20, 3) and image_size(tmp_path / "g.png") == (20, 12)
    (tmp_path / "t.png").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    for path in (tmp_path / "t.png", tmp_path / "missing.png"):
        errors = []
        for reader in (read_rgb, read_image, image_size):
            with pytest.raises(BadInputError) as info:
                reader(path)
            errors.append(str(info.value))
        assert len(set(errors)) == 1 and "\n" not in errors[0] and errors[0].startswith(f"{path}: "), errors
    # no other module decodes image files itself (depth PNGs have their own format; the generator's
    # lens encodes and decodes a JPEG in memory)
    root = Path(__file__).resolve().parents[2]
    allowed = {root / "undemon" / "formats" / "image.py", root / "undemon" / "formats" / "depth_png.py",
               root / "undemon" / "data" / "synth" / "lens.py"}
    for folder in ("undemon", "runtime", "export", "cli"):
        for path in sorted((root / folder).rglob("*.py")):
            calls = {n.attr for n in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
                     if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) and n.value.id == "cv2"}
            if path not in allowed:
                assert not calls & {"imread", "imdecode"}, path


def test_one_set_of_precisions() -> None:
    """The runtime's, the bundle's, training's and every command's precisions derive from
    undemon.precision; training's lack int8 only."""
    import ast
    from pathlib import Path

    from undemon.cli import bench, infer, serve, train
    from undemon.precision import ARITHMETIC, CHOICES, TRAINING
    from undemon.runtime import backends, bundle

    assert backends.PRECISIONS == ARITHMETIC and bundle.PRECISIONS == CHOICES == ("auto", *ARITHMETIC)
    assert set(CHOICES) - set(TRAINING) == {"int8"}
    for command, wanted in ((infer.depth, CHOICES), (infer.odometry, CHOICES), (bench.main, CHOICES),
                            (serve.main, CHOICES), (train.main, TRAINING)):
        choices = [p.type.choices for p in command.params if p.name == "precision"]
        assert choices and tuple(choices[0]) == wanted, command.name
    root = Path(__file__).resolve().parents[2]
    skip = {root / "undemon" / "precision.py"}
    for folder in ("undemon", "runtime", "export", "cli"):
        for path in sorted((root / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if path not in skip and isinstance(node, (ast.Tuple, ast.List)):
                    names = {e.value for e in node.elts if isinstance(e, ast.Constant)}
                    assert len(names & set(CHOICES)) < 3, f"{path}:{node.lineno} spells the precisions again"


def _py_files(*folders: str):
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    return root, [p for folder in folders for p in sorted((root / folder).rglob("*.py"))]


def test_path_length_depth_name_workers_and_fx_check_are_written_once() -> None:
    """Path length (undemon.trajectory.step_lengths), the per-image depth file's suffix, DECODE_WORKERS
    and the missing---fx check each stand in one module; the others use it."""
    import ast

    from undemon import trajectory
    from undemon.eval import pose_metrics
    from undemon.formats.prediction_source import INFER_DEPTH_SUFFIX
    from undemon.runtime import api, depth_job, odometry_job, pose_sinks, writers
    from undemon.runtime.serve import answers

    for user in (api, pose_sinks, answers, pose_metrics):
        assert user.path_length is trajectory.path_length, user.__name__
    assert odometry_job.DECODE_WORKERS is depth_job.DECODE_WORKERS
    assert writers.output_names("x", ("npy",)) == ["x" + INFER_DEPTH_SUFFIX]
    root, files = _py_files("undemon", "runtime", "export", "cli")
    homes = {"np.diff": "trajectory.py", "_depth.npy": "prediction_source.py", "DECODE_WORKERS": "depth_job.py",
             "need --fx": "intrinsics.py"}
    seen: set[str] = set()
    for path in files:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and ast.unparse(node.func) == "np.linalg.norm" and node.args \
                    and ast.unparse(node.args[0]).startswith("np.diff("):
                found.add("np.diff")  # a step length computed again
            elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                found |= {k for k in ("_depth.npy", "need --fx") if node.value == k or node.value.endswith(k)}
            elif isinstance(node, ast.JoinedStr) and ast.unparse(node).endswith(" need {name('fx')}\""):
                found.add("need --fx")  # the check itself, its fields named by the caller (--fx, a request's fx)
            elif isinstance(node, ast.Assign) and any(ast.unparse(t) == "DECODE_WORKERS" for t in node.targets):
                found.add("DECODE_WORKERS")
            elif isinstance(node, ast.FunctionDef) and node.name.lstrip("_") in ("path_length", "first_line"):
                assert path.name in ("trajectory.py", "errors.py"), f"{path}: {node.name} again"
        for what in found:
            assert path.name == homes[what], f"{path} has its own {what}"
        seen |= found
    assert seen == set(homes)  # the scan finds each in its home


def test_one_translation_scale_default() -> None:
    """PoseNet, the training config and the pose probe start from the same translation factor."""
    pytest.importorskip("torch")
    import inspect

    from benchmark_scripts import load_benchmark

    from undemon.nets.pose_net import TRANSLATION_SCALE, PoseNet
    from undemon.train.config import TrainConfig

    ProbeConfig = load_benchmark("pose_probe").ProbeConfig

    assert inspect.signature(PoseNet).parameters["translation_scale"].default == TRANSLATION_SCALE
    assert TrainConfig().pose_translation_scale == ProbeConfig().translation_scale == TRANSLATION_SCALE
