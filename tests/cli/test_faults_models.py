"""Bad models and checkpoints for every command that loads one: missing, empty, truncated, not
ONNX / not a checkpoint, the wrong kind, metadata of a newer format, metadata that does not fit
the graph, and checkpoints that try to run code on load (refused, and the payload's side effect
is checked not to have happened). Each: a one-line error naming the file, exit code 2.
"""

from __future__ import annotations

import json
import os
import pickle
import shutil
from pathlib import Path

import onnx
import pytest
import torch

from cli_checks import one_line_error as _one_line_error
from cli_checks import run as _run
from undemon.cli.bench import main as bench_main
from undemon.cli.evaluate import main as eval_main
from undemon.cli.export import main as export_main
from undemon.cli.infer import main as infer_main
from undemon.cli.train import main as train_main


def _with_props(src: Path, dst: Path, **changes: str | None) -> Path:
    """Copy of the ONNX file ``src`` with metadata keys changed (None: removed)."""
    model = onnx.load(str(src))
    props = {p.key: p.value for p in model.metadata_props}
    for key, value in changes.items():
        if value is None:
            props.pop(key, None)
        else:
            props[key] = value
    del model.metadata_props[:]
    for key, value in props.items():
        model.metadata_props.add(key=key, value=value)
    dst.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(dst))
    return dst


#: the least ``model.json`` a model folder needs
SUMMARY = '{"format": "undemon-model", "format_version": 1}'


def _bundle(root: Path, name: str, disp: bytes | Path | None, pose: bytes | Path | None,
            summary: str | None = SUMMARY) -> Path:
    """A model folder ``root/name`` with the given disp.onnx / pose.onnx (bytes, a file to copy, None)
    and ``summary`` as its model.json (None: none)."""
    folder = root / name
    folder.mkdir(parents=True)
    for file, what in (("disp.onnx", disp), ("pose.onnx", pose)):
        if isinstance(what, Path):
            shutil.copy(what, folder / file)
        elif what is not None:
            (folder / file).write_bytes(what)
    if summary is not None:
        (folder / "model.json").write_text(summary)
    return folder


@pytest.fixture(scope="module")
def bad_models(tiny_model_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, str]]:
    """name -> (model folder or file, text the error must contain)."""
    root = tmp_path_factory.mktemp("bad_models")
    disp, pose = tiny_model_dir / "disp.onnx", tiny_model_dir / "pose.onnx"
    data = disp.read_bytes()
    newer = _with_props(disp, root / "newer_src" / "disp.onnx", undemon_format_version="2")
    plain = _with_props(disp, root / "plain_src" / "disp.onnx", undemon_format_version=None)
    nan = _with_props(disp, root / "bad_number_src" / "disp.onnx", fx_px="twelve")
    size = _with_props(disp, root / "size_src" / "disp.onnx", input_height="256")
    return {
        "missing folder": (root / "nowhere", "model folder not found"),
        "no disp.onnx": (_bundle(root, "pose_only", None, pose), "no disp.onnx in this model folder"),
        "empty": (_bundle(root, "empty", b"", pose), "model file is empty"),
        "truncated": (_bundle(root, "truncated", data[: len(data) // 2], pose), "not a readable ONNX model"),
        "text": (_bundle(root, "text", b"hello, not a model", pose), "not a readable ONNX model"),
        "png as model": (_bundle(root, "png", b"\x89PNG\r\n\x1a\n" + bytes(64), pose), "not a readable ONNX model"),
        "pose as depth": (pose, "is the ego-motion model"),
        "swapped folder": (_bundle(root, "swapped", pose, disp), "is the ego-motion model"),
        "newer format": (_bundle(root, "newer", newer, pose), "newer format"),
        "not undemon": (_bundle(root, "plain", plain, pose), "not an undemon model"),
        "bad number": (_bundle(root, "bad_number", nan, pose), "fx_px='twelve' is not a valid number"),
        "metadata vs graph": (_bundle(root, "size", size, pose), "does not match its metadata"),
        "no model.json": (_bundle(root, "no_summary", disp, pose, summary=None), "no model.json in this model folder"),
        "model.json not JSON": (_bundle(root, "bad_summary", disp, pose, summary="{ not json"),
                                "model.json: not a readable model summary"),
        "model.json of another format": (_bundle(root, "other_summary", disp, pose, summary='{"format": "keras"}'),
                                         "model.json: not an undemon model summary"),
        "model.json newer": (_bundle(root, "newer_summary", disp, pose,
                                     summary='{"format": "undemon-model", "format_version": 9}'),
                             "model.json: model format version 9 is newer"),
        "mixed exports": (_bundle(root, "mixed", disp, pose, summary=json.dumps(
            {"format": "undemon-model", "format_version": 1,
             "files": {"disp": {"file": "disp.onnx", "bytes": disp.stat().st_size + 1}}})),
                          "model.json: lists disp.onnx with"),
    }


CASES = ["missing folder", "no disp.onnx", "empty", "truncated", "text", "png as model", "pose as depth",
         "swapped folder", "newer format", "not undemon", "bad number", "metadata vs graph", "no model.json",
         "model.json not JSON", "model.json of another format", "model.json newer", "mixed exports"]


@pytest.mark.parametrize("backend", ["onnxruntime", "openvino"])
def test_a_truncated_model_says_what_is_wrong_on_every_backend(backend: str, bad_models: dict,
                                                              tmp_path: Path) -> None:
    """OpenVINO's message starts with source locations ("Exception from src/...core.cpp:84:"): the
    error line quotes what it says about the model instead."""
    import cv2
    import numpy as np

    pytest.importorskip(backend)
    model, message = bad_models["truncated"]
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.full((32, 64, 3), 100, np.uint8))
    res = _run(infer_main, "depth", image, "--out", tmp_path / "out", "--model", model, "--backend", backend)
    line = _one_line_error(res, 2, message)
    detail = line.split("(truncated or another format): ", 1)[1]
    assert detail and not detail.startswith("Exception from") and not detail.rstrip().endswith(":"), line


@pytest.mark.parametrize("case", CASES)
def test_bad_depth_model_for_infer_and_eval(case: str, bad_models: dict, tmp_path: Path) -> None:
    import cv2
    import numpy as np

    model, message = bad_models[case]
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.full((32, 64, 3), 100, np.uint8))
    out = tmp_path / "out"
    _one_line_error(_run(infer_main, "depth", image, "--out", out, "--model", model), 2, message)
    assert not out.exists()  # refused before any output: no folder either
    split = tmp_path / "split.txt"
    split.write_text("2000_01_01/2000_01_01_drive_0000_sync 0000000000 l\n")
    (tmp_path / "data").mkdir()
    res = _run(eval_main, "depth", "--data", tmp_path / "data", "--split", split, "--model", model)
    _one_line_error(res, 2, message)


def test_bad_pose_models_for_odometry_and_bench(tiny_model_dir: Path, bad_models: dict, tmp_path: Path) -> None:
    import cv2
    import numpy as np

    seq = tmp_path / "seq"
    seq.mkdir()
    for i in range(3):
        cv2.imwrite(str(seq / f"{i:06d}.png"), np.full((32, 64, 3), 50 * i, np.uint8))
    root = tmp_path / "models"
    disp, pose = tiny_model_dir / "disp.onnx", tiny_model_dir / "pose.onnx"
    pose_data = pose.read_bytes()
    cases = [
        (_bundle(root, "no_pose", disp, None), "no pose.onnx in this model folder"),
        (_bundle(root, "trunc_pose", disp, pose_data[:1000]), "not a readable ONNX model"),
        (disp, "is the depth model"),
        (bad_models["swapped folder"][0], "is the depth model"),
        (_bundle(root, "newer_pose", disp, _with_props(pose, root / "np" / "pose.onnx", undemon_format_version="9")),
         "newer format"),
    ]
    for model, message in cases:
        out = tmp_path / "out"
        _one_line_error(_run(infer_main, "odometry", seq, "--out", out, "--model", model), 2, message)
        assert not out.exists()  # refused before any output
    bench = ("--quick", "--no-end-to-end", "--no-profile", "--runtime", "onnxruntime-fp32")
    for case in ("missing folder", "truncated", "swapped folder", "newer format"):
        model, message = bad_models[case]
        message = {"missing folder": "no disp.onnx"}.get(case, message)
        _one_line_error(_run(bench_main, "--model", model, *bench), 2, message)


class Payload:
    """Unpickling this runs ``touch MARKER`` (a stand-in for any code)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch '{self.marker}'",))


@pytest.fixture(scope="module")
def bad_checkpoints(tiny_checkpoint: Path, tiny_model_dir: Path,
                    tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, tuple[Path, str]], Path]:
    """(name -> (checkpoint file, text the error must contain), the marker the payloads would create)."""
    root = tmp_path_factory.mktemp("bad_checkpoints")
    marker = root / "PWNED"
    good = torch.load(tiny_checkpoint, weights_only=True)
    data = tiny_checkpoint.read_bytes()

    def save(name: str, obj: object) -> Path:
        torch.save(obj, root / name)
        return root / name

    (root / "empty.pt").write_bytes(b"")
    (root / "truncated.pt").write_bytes(data[: len(data) // 2])
    (root / "text.pt").write_text("not a checkpoint\n")
    (root / "raw_payload.pt").write_bytes(pickle.dumps(Payload(marker)))
    shutil.copy(tiny_model_dir / "disp.onnx", root / "model.onnx")
    misfit = dict(good, config=dict(good["config"], width_mult=0.125))
    cases = {
        "missing": (root / "missing.pt", "checkpoint not found"),
        "empty": (root / "empty.pt", "checkpoint is empty"),
        "truncated": (root / "truncated.pt", "not a readable undemon checkpoint"),
        "text": (root / "text.pt", "not a PyTorch checkpoint"),
        "onnx": (root / "model.onnx", "an ONNX model?"),
        "foreign": (save("foreign.pt", {"weights": torch.zeros(3)}), "not an undemon checkpoint"),
        "newer": (save("newer.pt", dict(good, format_version=99)), "newer than this undemon supports"),
        "lacks camera": (save("nocam.pt", {k: v for k, v in good.items() if k != "camera"}), "lacks camera"),
        "payload": (save("payload.pt", dict(good, extra=Payload(marker))), "refused to load"),
        "raw payload": (root / "raw_payload.pt", "refused to load"),
    }
    return {**cases, "misfit": (save("misfit.pt", misfit), "weights do not fit")}, marker


def test_payload_would_run_if_unpickled(bad_checkpoints: tuple[dict, Path], tmp_path: Path) -> None:
    """The malicious files are live: a plain unpickle does run their code (so the refusals below mean it)."""
    marker = tmp_path / "ran"
    pickle.loads(pickle.dumps(Payload(marker)))
    assert marker.exists()


@pytest.mark.parametrize("case", ["missing", "empty", "truncated", "text", "onnx", "foreign", "newer",
                                  "lacks camera", "payload", "raw payload", "misfit"])
def test_bad_checkpoint_for_export(case: str, bad_checkpoints: tuple[dict, Path], tmp_path: Path) -> None:
    cases, marker = bad_checkpoints
    path, message = cases[case]
    out = tmp_path / "export"
    _one_line_error(_run(export_main, path, "--out", out), 2, path.name, message)
    assert not marker.exists(), "the checkpoint's code ran"
    assert not out.exists()


@pytest.mark.parametrize("case", ["truncated", "text", "foreign", "newer", "payload", "raw payload"])
def test_bad_last_checkpoint_for_train_resume(case: str, bad_checkpoints: tuple[dict, Path], tmp_path: Path) -> None:
    cases, marker = bad_checkpoints
    path, message = cases[case]
    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(path, run / "last.pt")
    before = sorted(p.name for p in run.iterdir())
    res = _run(train_main, "--data", tmp_path / "no_data_needed", "--out", run, "--resume", "--device", "cpu")
    _one_line_error(res, 2, "last.pt", message)
    assert not marker.exists(), "the checkpoint's code ran"
    assert sorted(p.name for p in run.iterdir()) == before  # nothing written or removed
