"""ModelBundle: loading, session settings, and refusal of wrong, newer, broken or missing models."""

from __future__ import annotations

import shutil
from pathlib import Path

import onnx
import pytest

from undemon.errors import ModelError
from undemon.runtime import bundle as bundle_mod
from undemon.runtime.bundle import ModelBundle, OnnxModel
from undemon.runtime.session import default_threads


def _rewrite_meta(src: Path, dst: Path, **changes: str) -> Path:
    model = onnx.load(str(src))
    props = {p.key: p.value for p in model.metadata_props}
    props.update(changes)
    del model.metadata_props[:]
    onnx.helper.set_model_props(model, props)
    onnx.save(model, str(dst))
    return dst


def test_load_folder_and_session_settings(tiny_model_dir: Path) -> None:
    b = ModelBundle.load(tiny_model_dir, threads=1, backend="onnxruntime")
    assert b.disp.metadata.kind == "disp" and b.pose.metadata.kind == "pose"
    assert b.disp.output_names == ("disp",) and b.pose.input_name == "snippet"
    assert (b.disp.backend, b.disp.precision) == ("onnxruntime", "fp32")
    opts = b.disp.session.session.get_session_options()
    assert opts.intra_op_num_threads == 1 and opts.inter_op_num_threads == 1
    assert str(opts.graph_optimization_level).endswith("ORT_ENABLE_ALL")
    assert str(opts.execution_mode).endswith("ORT_SEQUENTIAL")
    default = ModelBundle.load(tiny_model_dir, need=("disp",), backend="onnxruntime")
    assert default.disp.session.session.get_session_options().intra_op_num_threads == default_threads()
    assert not default.has("pose")
    with pytest.raises(ModelError, match="no pose model loaded"):
        _ = default.pose
    cam = b.disp.metadata.camera
    assert (cam.width, cam.height) == (256, 128)


def test_pose_model_given_as_depth_model_is_refused(tiny_model_dir: Path, tmp_path: Path) -> None:
    with pytest.raises(ModelError, match=r"pose.onnx: is the ego-motion model .*not the depth model"):
        ModelBundle.load(tiny_model_dir / "pose.onnx", need=("disp",))
    # a folder whose disp.onnx is really a pose graph
    shutil.copy(tiny_model_dir / "pose.onnx", tmp_path / "disp.onnx")
    with pytest.raises(ModelError, match="is the ego-motion model"):
        ModelBundle.load(tmp_path, need=("disp",))
    single = ModelBundle.load(tiny_model_dir / "disp.onnx", need=("disp",))
    assert single.has("disp") and not single.has("pose")


def test_newer_format_unknown_kind_and_bad_numbers(tiny_model_dir: Path, tmp_path: Path) -> None:
    newer = _rewrite_meta(tiny_model_dir / "disp.onnx", tmp_path / "newer.onnx", undemon_format_version="2")
    with pytest.raises(ModelError, match="newer format"):
        OnnxModel.open(newer)
    weird = _rewrite_meta(tiny_model_dir / "disp.onnx", tmp_path / "weird.onnx", kind="segmentation")
    with pytest.raises(ModelError, match="unknown model kind"):
        OnnxModel.open(weird)
    bad = _rewrite_meta(tiny_model_dir / "disp.onnx", tmp_path / "bad.onnx", fx_px="abc")
    with pytest.raises(ModelError, match="fx_px"):
        OnnxModel.open(bad)
    lying = _rewrite_meta(tiny_model_dir / "disp.onnx", tmp_path / "lying.onnx", input_height="256")
    with pytest.raises(ModelError, match="does not match its metadata"):
        OnnxModel.open(lying)
    foreign = onnx.load(str(tiny_model_dir / "disp.onnx"))
    del foreign.metadata_props[:]
    onnx.save(foreign, str(tmp_path / "foreign.onnx"))
    with pytest.raises(ModelError, match="not an undemon model"):
        OnnxModel.open(tmp_path / "foreign.onnx")


def test_missing_empty_truncated_and_not_onnx(tiny_model_dir: Path, tmp_path: Path) -> None:
    with pytest.raises(ModelError, match="model folder not found"):
        ModelBundle.load(tmp_path / "nope")
    with pytest.raises(ModelError, match=r"no disp.onnx"):
        ModelBundle.load(tmp_path, need=("disp",))
    (tmp_path / "disp.onnx").write_bytes(b"")
    with pytest.raises(ModelError, match="empty"):
        ModelBundle.load(tmp_path, need=("disp",))
    data = (tiny_model_dir / "disp.onnx").read_bytes()
    (tmp_path / "disp.onnx").write_bytes(data[: len(data) // 3])
    with pytest.raises(ModelError, match="not a readable ONNX model"):
        ModelBundle.load(tmp_path, need=("disp",))
    (tmp_path / "disp.onnx").write_text("hello, I am text")
    with pytest.raises(ModelError, match="disp.onnx: not a readable ONNX model"):
        ModelBundle.load(tmp_path, need=("disp",))


def test_default_model_location_and_clear_error_when_missing(tiny_model_dir: Path, tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    assert bundle_mod.default_model_dir().parts[-2:] == ("models", "default")
    monkeypatch.setattr(bundle_mod, "default_model_dir", lambda: tmp_path / "default")
    with pytest.raises(ModelError, match="no bundled default model is installed"):
        ModelBundle.load(None, need=("disp",))
    shutil.copytree(tiny_model_dir, tmp_path / "default")
    assert ModelBundle.load(None).location == tmp_path / "default"
