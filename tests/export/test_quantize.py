"""int8 export: valid QDQ ONNX with precision int8, close to fp32, exact lean-graph rewrites, bundle choice.

The file-format and rewrite tests use a tiny network with signal-preserving (He) initialisation,
so that its disparity varies with the image (a default-initialised random net outputs an almost
constant 0.155). The accuracy tests quantise the bundled trained DispNet: a random network's int8
error depends on the streets and on the CPU's int8 kernels (it met the limits on a CPU with VNNI
and missed them on one without), a trained one's is what users get.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest

from undemon.errors import BadInputError, ModelError
from undemon.export.calibration import calibration_set, find_calibration_images
from undemon.export.lean_graph import (
    decompose_single_output_convs,
    pad_disparity_concats,
    prune_sliced_head,
    split_disparity_convs,
)
from undemon.export.quantize import QuantizeOptions, depth_differences, quantize_export, quantize_model
from undemon.model_format import ModelMetadata
from undemon.runtime.bundle import ModelBundle, default_model_dir

TINY = {"height": 128, "width": 256, "width_mult": 0.0625, "min_channels": 4, "snippet": 3}
CAMERA = {"fx": 180.0, "fy": 175.0, "cx": 127.0, "cy": 63.0, "width": 256, "height": 128}


def _synth(out: Path, seed: int, frames: int) -> Path:
    from click.testing import CliRunner

    from undemon.cli.synth import main as synth

    result = CliRunner().invoke(synth, [str(out), "--layout", "odometry", "--sequences", "1", "--frames", str(frames),
                                        "--height", "128", "--width", "256", "--seed", str(seed)])
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture(scope="module")
def frames(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(calibration drive, another drive for held-out checks), synthetic, 128x256.

    40 calibration frames: the rich presets jump the exposure (gain 0.6-1.5); 16 frames did not
    span the test drive's brightness and the int8 pose net clipped (rotation error 18% of the max).
    """
    root = tmp_path_factory.mktemp("quant_frames")
    return _synth(root / "calib", 1, 40), _synth(root / "test", 7, 6)


@pytest.fixture(scope="module")
def he_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """fp32 export of a tiny He-initialised checkpoint (disparity varies with the image)."""
    import torch
    from torch import nn

    from undemon.export import export_checkpoint
    from undemon.train.checkpoint import build_networks, save_checkpoint

    disp, pose = build_networks(TINY)
    torch.manual_seed(3)  # after building: the weights below do not depend on the nets' own init
    for net in (disp, pose):
        for m in net.modules():
            if isinstance(m, (nn.Conv2d, nn.Linear)):
                nn.init.kaiming_normal_(m.weight, nonlinearity="relu")
                nn.init.normal_(m.bias, 0.0, 0.05)
    for head in disp.disp_heads.values():  # large logits: disparities span ~0.02-0.27, like a trained net's
        nn.init.normal_(head.conv.weight, 0.0, 10.0 * (1.0 / (head.conv.in_channels * 9)) ** 0.5)
    root = tmp_path_factory.mktemp("he_model")
    state = {"step": 1, "config": dict(TINY), "disp_net": disp.state_dict(), "pose_net": pose.state_dict(),
             "camera": dict(CAMERA), "baseline_m": 0.54}
    ckpt = save_checkpoint(root / "he.pt", state)
    export_checkpoint(ckpt, root / "fp32")
    return root / "fp32"


@pytest.fixture(scope="module")
def int8_dir(he_model: Path, frames: tuple[Path, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("int8") / "model"
    shutil.copytree(he_model, out)
    quantize_export(out, frames[0], kinds=("disp", "pose"))
    return out


@pytest.fixture(scope="module")
def trained_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The bundled trained model's fp32 files, in a folder of their own."""
    out = tmp_path_factory.mktemp("trained") / "model"
    out.mkdir()
    for name in ("disp.onnx", "pose.onnx", "model.json"):
        shutil.copy(default_model_dir() / name, out / name)
    return out


@pytest.fixture(scope="module")
def trained_int8_dir(trained_model: Path, frames: tuple[Path, Path],
                     tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The trained DispNet quantised by the default recipe on the calibration drive."""
    out = tmp_path_factory.mktemp("trained_int8") / "model"
    shutil.copytree(trained_model, out)
    quantize_export(out, frames[0], kinds=("disp",))
    return out


def _outputs(path: Path, inputs: list[np.ndarray]) -> np.ndarray:
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    name = sess.get_inputs()[0].name
    return np.stack([sess.run(None, {name: x})[0] for x in inputs])


@pytest.mark.slow  # with the others on int8_dir: its quantisation takes over 10 s
def test_int8_files_are_valid_qdq_with_int8_metadata(int8_dir: Path) -> None:
    assert sorted(p.name for p in int8_dir.iterdir()) == ["disp.onnx", "disp_int8.onnx", "model.json", "pose.onnx",
                                                          "pose_int8.onnx"]
    for kind in ("disp", "pose"):
        fp32 = onnx.load(str(int8_dir / f"{kind}.onnx"))
        int8 = onnx.load(str(int8_dir / f"{kind}_int8.onnx"))
        onnx.checker.check_model(int8, full_check=True)
        ops = {n.op_type for n in int8.graph.node}
        assert {"QuantizeLinear", "DequantizeLinear"} <= ops
        weights = [t for t in int8.graph.initializer if t.data_type == onnx.TensorProto.INT8]
        assert weights and sum(int(np.prod(t.dims)) for t in weights) > 0.9 * sum(
            int(np.prod(t.dims)) for t in fp32.graph.initializer if len(t.dims) == 4)  # convs are int8
        p32 = {p.key: p.value for p in fp32.metadata_props}
        p8 = {p.key: p.value for p in int8.metadata_props}
        assert p8["precision"] == "int8" and p32["precision"] == "fp32"
        assert {k: v for k, v in p8.items() if k in p32 and k != "precision"} == {
            k: v for k, v in p32.items() if k != "precision"}  # the rest of the metadata is kept
        assert "per-channel" in p8["quantization"] and "calibration" in p8["calibration"]
        assert ModelMetadata.from_props(p8, kind).precision == "int8"
        # same interface as the fp32 file: the runtime can open it
        sess = ort.InferenceSession(str(int8_dir / f"{kind}_int8.onnx"), providers=["CPUExecutionProvider"])
        ref = ort.InferenceSession(str(int8_dir / f"{kind}.onnx"), providers=["CPUExecutionProvider"])
        assert [(i.name, i.shape) for i in sess.get_inputs()] == [(i.name, i.shape) for i in ref.get_inputs()]
        assert [(o.name, o.shape) for o in sess.get_outputs()] == [(o.name, o.shape) for o in ref.get_outputs()]
    summary = json.loads((int8_dir / "model.json").read_text())
    assert summary["precision"] == "fp32" and set(summary["int8"]) == {"disp", "pose"}
    assert summary["int8"]["disp"]["file"] == "disp_int8.onnx"
    assert summary["int8"]["disp"]["error_vs_fp32"]["inputs"] == 4


#: the int8 limits of the runtime's contract (CONTRIBUTING.md; tests/runtime/test_backends.py):
#: mean and 99.9th-percentile relative difference from fp32
INT8_MEAN, INT8_TAIL = 0.025, 0.25


def test_int8_depth_is_close_to_fp32_on_another_drive(trained_int8_dir: Path, frames: tuple[Path, Path]) -> None:
    # held-out frames of a drive the calibrator never saw
    meta = ModelBundle.load(trained_int8_dir, need=("disp",), precision="fp32").disp.metadata
    test = calibration_set(frames[1], meta, count=6, held_out=0).calib
    ref = _outputs(trained_int8_dir / "disp.onnx", test)
    got = _outputs(trained_int8_dir / "disp_int8.onnx", test)
    signal = ref.std(axis=(2, 3, 4)).mean()  # spatial spread of the fp32 disparity in each image
    assert signal > 5e-3  # the network's output depends on the image (else the test proves nothing)
    err = got - ref
    rel_depth = depth_differences(ref, got, meta)  # as the depth evaluation sees it (<= 80 m)
    corr = np.corrcoef(ref.ravel(), got.ravel())[0, 1]
    # measured (AMD Zen 5, VNNI): rms error 2.7% of the spread, depth rel. diff 1.1% mean /
    # 3.8% p99, corr 0.9997; a broken quantisation is off by tens of percent
    assert np.sqrt((err ** 2).mean()) < 0.15 * signal
    assert rel_depth.size > 0.5 * ref.size
    assert rel_depth.mean() < INT8_MEAN and np.percentile(rel_depth, 99.9) < INT8_TAIL
    assert corr > 0.99


@pytest.mark.slow  # with the others on int8_dir: its quantisation takes over 10 s
def test_int8_pose_is_close_to_fp32(int8_dir: Path, frames: tuple[Path, Path]) -> None:
    meta = ModelBundle.load(int8_dir, need=("pose",), precision="fp32").pose.metadata
    test = calibration_set(frames[1], meta, count=4, held_out=0).calib
    ref, got = _outputs(int8_dir / "pose.onnx", test), _outputs(int8_dir / "pose_int8.onnx", test)
    t_ref, t_got = ref[..., :3].reshape(-1, 3), got[..., :3].reshape(-1, 3)
    rel = np.linalg.norm(t_got - t_ref, axis=1) / np.linalg.norm(t_ref, axis=1)
    # measured 2-5% on this 4-16 channel net and 2-3% on a paper-size stand-in: why the pose net
    # stays fp32 by default; a broken quantisation is off by ~100%
    assert rel.mean() < 0.15
    assert np.abs(got[..., 3:] - ref[..., 3:]).max() < 0.1 * np.abs(ref[..., 3:]).max() + 1e-4


@pytest.mark.slow  # with the others on int8_dir: its quantisation takes over 10 s
def test_bundle_prefers_int8_and_can_be_told(int8_dir: Path, tiny_model_dir: Path) -> None:
    auto = ModelBundle.load(int8_dir, need=("disp", "pose"))
    assert auto.disp.path.name == "disp_int8.onnx" and auto.disp.metadata.precision == "int8"
    assert auto.pose.path.name == "pose_int8.onnx"
    fp32 = ModelBundle.load(int8_dir, need=("disp",), precision="fp32")
    assert fp32.disp.path.name == "disp.onnx" and fp32.disp.metadata.precision == "fp32"
    # a folder without int8 files: auto falls back to fp32, int8 is refused naming the file
    assert ModelBundle.load(tiny_model_dir, need=("disp",)).disp.path.name == "disp.onnx"
    with pytest.raises(ModelError, match="disp_int8.onnx"):
        ModelBundle.load(tiny_model_dir, need=("disp",), precision="int8")


@pytest.mark.parametrize("disparity", ["pad", "split"])
def test_lean_graph_rewrites_keep_the_function(disparity: str, he_model: Path, frames: tuple[Path, Path],
                                               tmp_path: Path) -> None:
    model = onnx.load(str(he_model / "disp.onnx"))
    convs_before = [n.op_type for n in model.graph.node].count("Conv")
    if disparity == "pad":
        assert len(pad_disparity_concats(model)) == 3  # the 3 decoder convs that read an upsampled disparity
    else:
        assert len(split_disparity_convs(model)) == 3
    assert len(prune_sliced_head(model)) == 1 and "Slice" not in [n.op_type for n in model.graph.node]
    assert len(decompose_single_output_convs(model)) >= 4
    onnx.checker.check_model(model, full_check=True)
    inits = {t.name: t for t in model.graph.initializer}
    convs = [n for n in model.graph.node if n.op_type == "Conv"]
    assert len(convs) > convs_before
    if disparity == "pad":  # every conv reading a concat now has a multiple of 4 input channels
        concats = {n.output[0] for n in model.graph.node if n.op_type == "Concat"}
        assert all(inits[c.input[1]].dims[1] % 4 == 0 for c in convs if c.input[0] in concats)
    onnx.save(model, str(tmp_path / "lean.onnx"))
    meta = ModelBundle.load(he_model, need=("disp",)).disp.metadata
    test = calibration_set(frames[1], meta, count=2, held_out=0).calib
    np.testing.assert_allclose(_outputs(tmp_path / "lean.onnx", test), _outputs(he_model / "disp.onnx", test),
                               rtol=1e-5, atol=1e-7)


def test_without_float_heads_is_less_accurate(trained_model: Path, frames: tuple[Path, Path],
                                             tmp_path: Path) -> None:
    """The recipe's float heads matter: quantising everything (per-tensor) is measurably worse
    (measured on the trained DispNet, AMD Zen 5: 1.1% against 1.75% mean relative disparity)."""
    meta = ModelBundle.load(trained_model, need=("disp",), precision="fp32").disp.metadata
    data = calibration_set(frames[0], meta, count=8, held_out=4)
    good = quantize_model(trained_model / "disp.onnx", tmp_path / "good.onnx", data.calib, data.held_out)
    crude = quantize_model(trained_model / "disp.onnx", tmp_path / "crude.onnx", data.calib, data.held_out,
                           options=QuantizeOptions(per_channel=False, float_heads=False, lean_graph=False))
    assert good.errors.rel_mean < crude.errors.rel_mean


def test_calibration_images_are_found_through_linked_folders(frames: tuple[Path, Path], tmp_path: Path) -> None:
    """A folder of links to drive folders (as a training mix is made) is searched like the folders
    themselves, each real folder once, and a loop of links ends."""
    drive = frames[1] / "sequences" / "00" / "image_2"
    links = tmp_path / "links"
    links.mkdir()
    (links / "drive_a").symlink_to(drive, target_is_directory=True)
    (links / "drive_b").symlink_to(drive, target_is_directory=True)  # the same folder again
    (links / "drive_a_loop").symlink_to(links, target_is_directory=True)
    groups = find_calibration_images(links)
    assert len(groups) == 1 and [p.name for p in groups[0]] == sorted(p.name for p in drive.iterdir())


def test_bad_calibration_input(he_model: Path, tmp_path: Path, frames: tuple[Path, Path]) -> None:
    empty = tmp_path / "empty"
    (empty / "depth_2").mkdir(parents=True)
    (empty / "depth_2" / "000000.png").write_bytes(b"")  # ground-truth folders are skipped
    with pytest.raises(BadInputError, match="no calibration images"):
        find_calibration_images(empty)
    with pytest.raises(BadInputError, match="must be a folder"):
        find_calibration_images(tmp_path / "missing")
    two = tmp_path / "two"
    two.mkdir()
    for name in ("a.png", "b.png"):
        shutil.copy(next((frames[1] / "sequences" / "00" / "image_2").iterdir()), two / name)
    pose_meta = ModelBundle.load(he_model, need=("pose",)).pose.metadata
    with pytest.raises(BadInputError, match="3 consecutive frames"):
        calibration_set(two, pose_meta)
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "x.png").write_bytes(b"not a png")
    disp_meta = ModelBundle.load(he_model, need=("disp",)).disp.metadata
    with pytest.raises(BadInputError, match="x.png"):
        calibration_set(broken, disp_meta)


@pytest.mark.slow  # with the others on int8_dir: its quantisation takes over 10 s
def test_refuses_to_requantise(int8_dir: Path, tmp_path: Path) -> None:
    x = [np.zeros((1, 3, 128, 256), np.float32)]
    with pytest.raises(ModelError, match="already int8"):
        quantize_model(int8_dir / "disp_int8.onnx", tmp_path / "again.onnx", x, x)
    assert not (tmp_path / "again.onnx").exists()
