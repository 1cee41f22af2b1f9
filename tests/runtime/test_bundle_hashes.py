"""A model folder is checked against its ``model.json`` at load: every model file of the networks
a task needs (fp32 and int8) against the recorded size and SHA-256, once per file, before any
backend reads it; the summary's values are validated. Each fault: one ``error: <file>: <problem>``
line on stderr (nothing from the backend) and exit code 2."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import one_line_error, run
from undemon.cli.infer import main as infer_main
from undemon.errors import ModelError
from undemon.runtime import bundle
from undemon.runtime.backends import openvino_available
from undemon.runtime.bundle import ModelBundle, default_model_dir

INFER = "from undemon.cli.infer import main; import sys; sys.argv[0] = 'undemon-infer'; main()"


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _garble(path: Path) -> None:
    """Same size, other bytes (a damaged copy: the size check alone would pass)."""
    path.write_bytes(np.random.default_rng(7).integers(0, 256, path.stat().st_size, np.uint8).tobytes())


def _edit_summary(folder: Path, change) -> None:  # a function of the parsed JSON
    path = folder / "model.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))


def _image(tmp_path: Path) -> Path:
    image = tmp_path / "frame.png"
    cv2.imwrite(str(image), np.full((32, 64, 3), 100, np.uint8))
    return image


def _infer_process(model: Path, image: Path, out: Path, *flags: str) -> subprocess.CompletedProcess[str]:
    """``undemon-infer depth`` in a real process: what the backends print on fd 2 is seen too."""
    return subprocess.run([sys.executable, "-c", INFER, "depth", str(image), "--out", str(out), "--model", str(model),
                           *flags], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("damaged, precision", [("disp.onnx", "auto"), ("disp.onnx", "fp32"),
                                                ("disp_int8.onnx", "auto"), ("disp_int8.onnx", "fp32")])
def test_a_damaged_file_is_one_line_whatever_runs(damaged: str, precision: str, tmp_path: Path) -> None:
    """The bundled model has both depth files: a damaged one is refused whichever of the two would
    run (auto runs the int8 file), with nothing but the error line on stderr."""
    folder = _copy(default_model_dir(), tmp_path / "model")
    _garble(folder / damaged)
    proc = _infer_process(folder, _image(tmp_path), tmp_path / "out", "--precision", precision)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines() == [proc.stderr.strip()], proc.stderr  # one line, no backend noise
    assert proc.stderr.startswith(f"error: {folder / damaged}: damaged or replaced: its SHA-256 is "), proc.stderr
    assert not (tmp_path / "out").exists()


def test_a_garbage_file_without_a_recorded_hash_gives_no_backend_noise(tiny_model_dir: Path, tmp_path: Path) -> None:
    """A hand-made folder (model.json without hashes): the backend's own refusal, one line."""
    folder = _copy(tiny_model_dir, tmp_path / "model")
    _edit_summary(folder, lambda d: d.pop("files"))
    _garble(folder / "disp.onnx")
    for backend in ("onnxruntime", "openvino"):
        if backend == "openvino" and not openvino_available():
            continue  # a plain onnxruntime install: its own check is the one above
        proc = _infer_process(folder, _image(tmp_path), tmp_path / "out", "--precision", "fp32", "--backend", backend)
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.splitlines() == [proc.stderr.strip()], proc.stderr
        assert proc.stderr.startswith(f"error: {folder / 'disp.onnx'}: not a readable ONNX model"), proc.stderr


def _set(key: str, value: object):
    return lambda d: d.__setitem__(key, value)


def _set_entry(section: str, key: str, value: object):
    return lambda d: d[section]["disp"].__setitem__(key, value)


@pytest.mark.parametrize("change, words", [
    (_set("baseline_m", "abc"), "baseline_m must be a positive finite number of metres, got 'abc'"),
    (_set("baseline_m", -0.5), "baseline_m must be a positive finite number of metres, got -0.5"),
    (_set("baseline_m", 0), "baseline_m must be a positive finite number"),
    (_set("baseline_m", True), "baseline_m must be a positive finite number"),
    (_set("baseline_m", 0.3), "baseline_m is 0.3 m, but disp.onnx's metadata says"),
    (_set("step", -3), "step must be a whole number >= 0, got -3"),
    (_set("precision", "fp64"), "precision must be one of fp32, bf16, int8, got 'fp64'"),
    (_set("int8", ["disp_int8.onnx"]), "\"int8\" must be an object"),
    (_set_entry("files", "sha256", "xyz"), "files.disp.sha256 must be 64 lower-case hex digits"),
    (_set_entry("files", "bytes", -1), "files.disp.bytes must be a whole number >= 0, got -1"),
    (_set_entry("files", "file", "other.onnx"), "files.disp.file must be 'disp.onnx', got 'other.onnx'"),
    (lambda d: d["files"].__setitem__("depth", {}), "files.depth: unknown model kind"),
])
def test_bad_values_in_model_json_are_refused(change, words: str, tiny_model_dir: Path,
                                              tmp_path: Path) -> None:
    folder = _copy(tiny_model_dir, tmp_path / "model")
    _edit_summary(folder, change)
    res = run(infer_main, "depth", _image(tmp_path), "--out", tmp_path / "out", "--model", folder)
    one_line_error(res, 2, f"{folder / 'model.json'}: ", words)


def test_an_infinite_baseline_is_refused(tiny_model_dir: Path, tmp_path: Path) -> None:
    folder = _copy(tiny_model_dir, tmp_path / "model")
    text = (folder / "model.json").read_text()
    data = json.loads(text)
    (folder / "model.json").write_text(text.replace(f'"baseline_m": {json.dumps(data["baseline_m"])}',
                                                    '"baseline_m": 1e999'))
    assert json.loads((folder / "model.json").read_text())["baseline_m"] == float("inf")
    with pytest.raises(ModelError, match="baseline_m must be a positive finite number of metres, got inf"):
        ModelBundle.load(folder, need=("disp",))


def test_a_model_json_without_hashes_still_loads_and_says_so(tiny_model_dir: Path, tmp_path: Path) -> None:
    folder = _copy(tiny_model_dir, tmp_path / "model")
    _edit_summary(folder, lambda d: d["files"]["disp"].pop("sha256"))
    loaded = ModelBundle.load(folder, need=("disp", "pose"), precision="fp32", backend="onnxruntime")
    assert loaded.unverified == ("disp.onnx",)
    assert "disp.onnx not verified: model.json records no sha256 for it" in loaded.describe()
    res = run(infer_main, "depth", _image(tmp_path), "--out", tmp_path / "out", "--model", folder)
    assert res.exit_code == 0, res.output
    assert "disp.onnx not verified" in res.output.splitlines()[0]
    verified = ModelBundle.load(tiny_model_dir, need=("disp", "pose"), precision="fp32", backend="onnxruntime")
    assert verified.unverified == () and "not verified" not in verified.describe()


def test_each_file_is_hashed_once_and_a_change_is_seen(tiny_model_dir: Path, tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    folder = _copy(tiny_model_dir, tmp_path / "model")
    hashed: list[str] = []
    real = bundle.file_sha256
    monkeypatch.setattr(bundle, "file_sha256", lambda path: hashed.append(Path(path).name) or real(path))
    bundle._sha256.cache_clear()
    for _ in range(3):  # the server loads one model per worker
        ModelBundle.load(folder, need=("disp", "pose"), precision="fp32", backend="onnxruntime")
    assert sorted(hashed) == ["disp.onnx", "pose.onnx"]
    stat = (folder / "pose.onnx").stat()
    _garble(folder / "pose.onnx")
    os.utime(folder / "pose.onnx", ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))
    with pytest.raises(ModelError, match=r"pose.onnx: damaged or replaced"):
        ModelBundle.load(folder, need=("pose",), precision="fp32", backend="onnxruntime")
    assert sorted(hashed) == ["disp.onnx", "pose.onnx", "pose.onnx"]
