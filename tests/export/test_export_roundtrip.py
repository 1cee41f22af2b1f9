"""Checkpoint -> ONNX: metadata, onnx.checker, onnxruntime == torch, atomic output, loud failures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from undemon.atomic import is_temp_file
from undemon.errors import BadInputError, ModelError, OutputError
from undemon.export import export_checkpoint
from undemon.export.equivalence import compare_with_onnxruntime
from undemon.export.wrappers import DispExport, PoseExport
from undemon.model_format import ModelMetadata
from undemon.train.checkpoint import build_networks, file_sha256, load_checkpoint


def _networks(checkpoint: Path) -> tuple[torch.nn.Module, torch.nn.Module]:
    state = load_checkpoint(checkpoint)
    disp, pose = build_networks(state["config"])
    disp.load_state_dict(state["disp_net"])
    pose.load_state_dict(state["pose_net"])
    return disp.eval(), pose.eval()


def _ort(path: Path) -> ort.InferenceSession:
    return ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])


def _street_like(h: int, w: int, seed: int) -> np.ndarray:
    """A structured image (sky gradient, road, textured blocks) instead of uniform noise."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w] / np.array([h, w])[:, None, None]
    img = np.stack([0.5 + 0.4 * y, 0.6 + 0.3 * y, 0.9 - 0.2 * y])
    img[:, int(0.6 * h):] = 0.3 + 0.05 * rng.random((3, h - int(0.6 * h), w))
    for _ in range(6):
        r, c = rng.integers(0, h // 2), rng.integers(0, w - 20)
        img[:, r:r + 30, c:c + 20] = rng.random((3, 1, 1))
    return np.clip(img + 0.02 * np.sin(40 * x), 0, 1).astype(np.float32)[None]


def test_files_metadata_and_checker(tiny_model_dir: Path, tiny_checkpoint: Path, tiny_spec: dict) -> None:
    cam = tiny_spec["camera"]
    names = sorted(p.name for p in tiny_model_dir.iterdir())
    assert names == ["disp.onnx", "model.json", "pose.onnx"]  # no temp files left over
    sha = file_sha256(tiny_checkpoint)
    for kind in ("disp", "pose"):
        model = onnx.load(str(tiny_model_dir / f"{kind}.onnx"))
        onnx.checker.check_model(model, full_check=True)
        assert max(o.version for o in model.opset_import if o.domain in ("", "ai.onnx")) >= 17
        props = {p.key: p.value for p in model.metadata_props}
        meta = ModelMetadata.from_props(props, kind)
        assert meta.kind == kind and props["undemon_format_version"] == "1" and props["precision"] == "fp32"
        assert props["input_convention"] == "RGB float32 NCHW in [0,1]"
        assert props["rotation_convention"] == "euler_xyz R=Rz*Ry*Rx radians; T_target->source"
        assert meta.checkpoint_sha256 == sha and meta.baseline_m == tiny_spec["baseline_m"]
        assert (meta.fx_px, meta.fy_px, meta.cx_px, meta.cy_px) == tuple(cam[k] for k in ("fx", "fy", "cx", "cy"))
        assert (meta.input_height, meta.input_width) == (128, 256)
        assert meta.snippet == 3 and meta.target_index == 1
        assert props["flip_about"] == "centre"  # the training flip's axis, from the checkpoint's options
        # static shapes, only the outputs the runtime needs
        dims = [[d.dim_value for d in v.type.tensor_type.shape.dim] for v in (*model.graph.input, *model.graph.output)]
        assert all(all(d > 0 for d in shape) for shape in dims)
        expected = {"disp": ([[1, 3, 128, 256], [1, 1, 128, 256]], ["disp"]),
                    "pose": ([[1, 9, 128, 256], [1, 2, 6]], ["poses"])}[kind]
        assert dims == expected[0] and [o.name for o in model.graph.output] == expected[1]
    summary = json.loads((tiny_model_dir / "model.json").read_text())
    assert summary["checkpoint_sha256"] == sha and summary["files"]["disp"]["outputs"] == {"disp": [1, 1, 128, 256]}
    checks = summary["equivalence"]["checks"]
    assert all(c["worst_ratio"] <= 1.0 for c in checks)
    for kind in ("disp.onnx", "pose.onnx"):  # random and real (generated street frames) inputs
        inputs = [c["input"] for c in checks if c["model"] == kind]
        assert "random" in inputs and any(i.startswith("synthetic street frame") for i in inputs)


def test_onnxruntime_matches_torch_on_new_inputs(tiny_model_dir: Path, tiny_checkpoint: Path) -> None:
    disp, pose = _networks(tiny_checkpoint)
    disp_sess, pose_sess = _ort(tiny_model_dir / "disp.onnx"), _ort(tiny_model_dir / "pose.onnx")
    for x in (np.random.default_rng(5).random((1, 3, 128, 256), dtype=np.float32), _street_like(128, 256, 1)):
        with torch.no_grad():
            ref = disp(torch.from_numpy(x))[0][:, :1].numpy()
        got = disp_sess.run(["disp"], {"image": x})[0]
        np.testing.assert_allclose(got, ref, rtol=1e-3, atol=1e-5)
        assert 0 < got.min() and got.max() <= 0.3  # fraction of width
    snippet = np.concatenate([_street_like(128, 256, s) for s in (1, 2, 3)], axis=1)
    with torch.no_grad():
        ref = pose(torch.from_numpy(snippet)).numpy()
    got = pose_sess.run(["poses"], {"snippet": snippet})[0]
    assert got.shape == (1, 2, 6)
    np.testing.assert_allclose(got, ref, rtol=1e-3, atol=1e-5)


def test_with_right_other_size_and_check_image(tiny_checkpoint: Path, tmp_path: Path, tiny_spec: dict) -> None:
    cam = tiny_spec["camera"]
    import cv2

    img = (_street_like(200, 300, 4)[0].transpose(1, 2, 0) * 255).astype(np.uint8)
    cv2.imwrite(str(tmp_path / "check.png"), img)
    result = export_checkpoint(tiny_checkpoint, tmp_path / "out", height=256, width=384, with_right=True,
                               check_images=[tmp_path / "check.png"])
    assert any("check image" in c.input for c in result.checks) and any(c.input == "random" for c in result.checks)
    sess = _ort(tmp_path / "out" / "disp.onnx")
    assert [o.name for o in sess.get_outputs()] == ["disp", "disp_right"]
    assert sess.get_inputs()[0].shape == [1, 3, 256, 384]
    meta = result.metadata["disp"]
    # the training camera (256x128) scaled to the export size (384x256)
    assert meta.fx_px == pytest.approx(cam["fx"] * 384 / 256)
    assert meta.fy_px == pytest.approx(cam["fy"] * 2)
    pose = result.metadata["pose"]  # the pose network keeps its training size (FC layer)
    assert (pose.input_height, pose.input_width) == (128, 256) and pose.fx_px == cam["fx"]
    assert any("pose.onnx keeps the training size" in n for n in result.notes)


def test_equivalence_check_fails_loudly(tiny_model_dir: Path, tiny_checkpoint: Path) -> None:
    disp, pose = _networks(tiny_checkpoint)
    data = (tiny_model_dir / "pose.onnx").read_bytes()
    x = np.random.default_rng(0).random((1, 9, 128, 256), dtype=np.float32)
    assert compare_with_onnxruntime("pose.onnx", PoseExport(pose), data, [("random", x)])[0].worst_ratio <= 1
    with torch.no_grad():  # a module that no longer matches the graph
        pose.translation.bias += 0.01
    with pytest.raises(ModelError, match="differs from torch"):
        compare_with_onnxruntime("pose.onnx", PoseExport(pose), data, [("random", x)])
    disp_data = (tiny_model_dir / "disp.onnx").read_bytes()
    with pytest.raises(ModelError, match="outputs"):  # right disparity expected, the graph has left only
        compare_with_onnxruntime("disp.onnx", DispExport(disp, with_right=True), disp_data, [("random", x[:, :3])])


def test_bad_checkpoint_size_and_output(tiny_checkpoint: Path, tmp_path: Path, tiny_spec: dict) -> None:
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ModelError, match="bad.pt"):
        export_checkpoint(bad, tmp_path / "o1")
    with pytest.raises(BadInputError, match="multiples of 128"):
        export_checkpoint(tiny_checkpoint, tmp_path / "o2", height=100)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError, match="cannot be written"):
        export_checkpoint(tiny_checkpoint, blocker / "sub")
    # weights that do not fit the config
    from undemon.train.checkpoint import save_checkpoint
    state = load_checkpoint(tiny_checkpoint)
    state["config"] = {**tiny_spec["config"], "width_mult": 0.125}
    body = {k: v for k, v in state.items() if k not in ("format", "format_version")}
    mismatched = save_checkpoint(tmp_path / "mismatch.pt", body)
    with pytest.raises(ModelError, match="do not fit"):
        export_checkpoint(mismatched, tmp_path / "o3")
    assert not (tmp_path / "o3" / "disp.onnx").exists()
    assert not [p for p in tmp_path.rglob("*") if is_temp_file(p)]


def test_metadata_without_flip_about_reads_as_the_centre_flip_and_an_unknown_one_is_refused(
        tiny_model_dir: Path) -> None:
    from undemon.data.augment import FLIP_CENTRES
    from undemon.errors import ModelError
    from undemon.model_format import FLIP_ABOUT

    assert FLIP_ABOUT == FLIP_CENTRES  # the runtime's names are the trainer's
    props = {p.key: p.value for p in onnx.load(str(tiny_model_dir / "pose.onnx")).metadata_props}
    older = {k: v for k, v in props.items() if k != "flip_about"}  # a model written before the key existed
    assert ModelMetadata.from_props(older, "pose.onnx").flip_about == "centre"
    with pytest.raises(ModelError, match="pose.onnx: unknown flip_about 'sideways'"):
        ModelMetadata.from_props({**props, "flip_about": "sideways"}, "pose.onnx")


@pytest.mark.slow
def test_a_model_folder_exports_again_at_another_size(tiny_model_dir: Path, tiny_checkpoint: Path,
                                                      tmp_path: Path, tiny_spec: dict) -> None:
    """The weights of an exported folder (the bundled model's kind of source) run at 256x512: the
    same network as the checkpoint's, the camera scaled, the summary's origin kept."""
    result = export_checkpoint(tiny_model_dir, tmp_path / "big", height=256, width=512)
    assert _ort(tmp_path / "big" / "disp.onnx").get_inputs()[0].shape == [1, 3, 256, 512]
    direct = export_checkpoint(tiny_checkpoint, tmp_path / "direct", height=256, width=512)
    x = _street_like(256, 512, 5)
    got = _ort(tmp_path / "big" / "disp.onnx").run(None, {"image": x})[0]
    want = _ort(tmp_path / "direct" / "disp.onnx").run(None, {"image": x})[0]
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-7)
    meta, cam = result.metadata["disp"], tiny_spec["camera"]
    assert meta.fx_px == pytest.approx(cam["fx"] * 2) and meta.cy_px == pytest.approx(direct.metadata["disp"].cy_px)
    assert meta.checkpoint_sha256 == file_sha256(tiny_checkpoint)
    summary = json.loads((tmp_path / "big" / "model.json").read_text())
    assert summary["checkpoint"] == tiny_checkpoint.name and summary["config"] == json.loads(
        (tiny_model_dir / "model.json").read_text())["config"]
    assert summary["baseline_m"] == pytest.approx(tiny_spec["baseline_m"])


def test_a_folder_that_is_not_a_model_is_refused_in_one_line(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(ModelError, match="not a model folder"):
        export_checkpoint(tmp_path / "empty", tmp_path / "out")
    assert not (tmp_path / "out" / "disp.onnx").exists()
