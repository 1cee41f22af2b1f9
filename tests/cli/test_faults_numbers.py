"""NaN and inf never reach an output file silently.

Hand-built ONNX graphs (``onnx.helper``) with valid undemon metadata stand in for a network that
misbehaves on some pixels / frames:

* depth: disp = -0.05 * log(R) + 0 * sqrt(G - 0.5): NaN where G < 0.5, +inf where R = 0,
  0 where R = 1, a normal disparity elsewhere. Non-finite and non-positive disparity must be
  invalid: NaN in ``.npy``, 0 in the 16-bit PNG, black in the colour PNG, and counted.
* pose: poses = 0 * sqrt(mean(target frame) - 0.1) + a constant forward drive (STEP_M per frame):
  NaN for a dark target frame. The run must stop with an error naming the window and keep the finite poses so far.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import onnx
import pytest
from click.testing import CliRunner
from onnx import TensorProto, helper

import undemon
from undemon.cli.infer import main as infer_main
from undemon.formats import read_depth_png, read_kitti_poses
from undemon.model_format import FORMAT_VERSION, ModelMetadata
from undemon.runtime.writers import colorize_disparity

H, W = 128, 256
STEP_M = 0.5  # the stand-in pose model's camera drives STEP_M forward (+z) per frame


def _metadata(kind: str) -> dict[str, str]:
    return ModelMetadata(kind=kind, format_version=FORMAT_VERSION, input_height=H, input_width=W, snippet=3,
                         target_index=1, baseline_m=0.54, fx_px=180.0, fy_px=180.0, cx_px=W / 2, cy_px=H / 2,
                         checkpoint_sha256="0" * 64, precision="fp32",
                         undemon_version=undemon.__version__).to_props()


def _save(graph: onnx.GraphProto, kind: str, path: Path) -> Path:
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)], ir_version=8)
    for key, value in _metadata(kind).items():
        model.metadata_props.add(key=key, value=value)
    onnx.checker.check_model(model)
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))
    return path


def _const(name: str, values: object, dtype: int = TensorProto.FLOAT) -> onnx.TensorProto:
    arr = np.asarray(values, dtype=np.float32 if dtype == TensorProto.FLOAT else np.int64)
    return helper.make_tensor(name, dtype, arr.shape, arr.ravel().tolist())


def nan_disp_model(path: Path) -> Path:
    """disp = -0.05 log(R) + 0 sqrt(G - 0.5) on image [1, 3, H, W] -> disp [1, 1, H, W]."""
    inits = [_const("c0", [0], TensorProto.INT64), _const("c1", [1], TensorProto.INT64),
             _const("c2", [2], TensorProto.INT64), _const("half", 0.5), _const("k", -0.05), _const("zero", 0.0)]
    nodes = [
        helper.make_node("Slice", ["image", "c0", "c1", "c1"], ["R"]),
        helper.make_node("Slice", ["image", "c1", "c2", "c1"], ["G"]),
        helper.make_node("Log", ["R"], ["logR"]),
        helper.make_node("Mul", ["logR", "k"], ["a"]),
        helper.make_node("Sub", ["G", "half"], ["g"]),
        helper.make_node("Sqrt", ["g"], ["s"]),
        helper.make_node("Mul", ["s", "zero"], ["z"]),
        helper.make_node("Add", ["a", "z"], ["disp"]),
    ]
    graph = helper.make_graph(nodes, "nan_disp",
                              [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, H, W])],
                              [helper.make_tensor_value_info("disp", TensorProto.FLOAT, [1, 1, H, W])], inits)
    return _save(graph, "disp", path)


def nan_pose_model(path: Path) -> Path:
    """poses [1, 2, 6] = 0 sqrt(mean(target) - 0.1) + forward drive, from snippet [1, 9, H, W].

    Driving forward, a point moves back in the next camera: T_{k->k+1} t_z = -STEP_M, T_{k->k-1} t_z = +STEP_M.
    """
    step = np.zeros((1, 2, 6), np.float32)
    step[0, 0, 2], step[0, 1, 2] = STEP_M, -STEP_M  # sources in time order: k-1, k+1
    inits = [_const("c0", [0], TensorProto.INT64), _const("c1", [1], TensorProto.INT64),
             _const("c3", [3], TensorProto.INT64), _const("floor", 0.1), _const("zero", 0.0),
             _const("shape", [1, 1, 1], TensorProto.INT64), _const("step", step)]
    nodes = [
        helper.make_node("Slice", ["snippet", "c0", "c3", "c1"], ["target"]),
        helper.make_node("ReduceMean", ["target"], ["m4"], axes=[1, 2, 3], keepdims=1),
        helper.make_node("Reshape", ["m4", "shape"], ["m"]),
        helper.make_node("Sub", ["m", "floor"], ["d"]),
        helper.make_node("Sqrt", ["d"], ["s"]),
        helper.make_node("Mul", ["s", "zero"], ["z"]),
        helper.make_node("Add", ["z", "step"], ["poses"]),
    ]
    graph = helper.make_graph(nodes, "nan_pose",
                              [helper.make_tensor_value_info("snippet", TensorProto.FLOAT, [1, 9, H, W])],
                              [helper.make_tensor_value_info("poses", TensorProto.FLOAT, [1, 2, 6])], inits)
    return _save(graph, "pose", path)


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("nan_models")
    nan_disp_model(folder / "disp.onnx")
    nan_pose_model(folder / "pose.onnx")
    (folder / "model.json").write_text(f'{{"format": "undemon-model", "format_version": {FORMAT_VERSION}}}')
    return folder


def _classes() -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """An RGB image made of four pixel classes, and the class masks."""
    rng = np.random.default_rng(0)
    label = rng.integers(0, 4, (H, W))
    rgb = np.zeros((H, W, 3), np.uint8)
    rgb[..., 0] = np.choose(label, [128, 128, 0, 255])  # R
    rgb[..., 1] = np.choose(label, [255, 0, 255, 255])  # G
    masks = {"valid": label == 0, "nan": label == 1, "inf": label == 2, "zero": label == 3}
    return rgb, masks


def test_non_finite_disparity_is_invalid_everywhere_and_counted(models: Path, tmp_path: Path) -> None:
    rgb, masks = _classes()
    cv2.imwrite(str(tmp_path / "img.png"), rgb[..., ::-1])
    cv2.imwrite(str(tmp_path / "fine.png"), np.full((H, W, 3), (0, 255, 128), np.uint8))  # BGR: R=128, G=255
    out = tmp_path / "out"
    res = CliRunner().invoke(infer_main, ["depth", str(tmp_path / "img.png"), str(tmp_path / "fine.png"),
                                          "--out", str(out), "--model", str(models), "--precision", "fp32",
                                          "--save", "npy,depth16,color"])
    assert res.exit_code == 0, res.output
    invalid = int((~masks["valid"]).sum())
    assert 0 < invalid < H * W
    assert f"{invalid} invalid pixels in 1 image;" in res.output
    assert f"img.png: {invalid} invalid pixels" in res.output
    depth = np.load(out / "img_depth.npy")
    assert np.array_equal(np.isnan(depth), ~masks["valid"])  # NaN, inf and 0 disparity: all NaN depth
    assert np.isfinite(depth[masks["valid"]]).all() and (depth[masks["valid"]] > 0).all()
    expected = 180.0 * 0.54 / (-0.05 * np.log(np.float32(128) / 255) * W)  # f b / (d W)
    np.testing.assert_allclose(depth[masks["valid"]], expected, rtol=1e-4)
    png = read_depth_png(out / "img_depth.png")
    assert np.array_equal(png == 0, ~masks["valid"])
    assert (colorize_disparity(np.where(masks["valid"], 1.0, np.nan))[~masks["valid"]] == 0).all()  # exact
    colour = cv2.imread(str(out / "img_disp.jpg"))  # JPEG: black up to its compression noise
    assert np.median(colour[~masks["valid"]]) < 10 and colour[~masks["valid"]].mean() < 40
    assert np.isfinite(np.load(out / "fine_depth.npy")).all()


def test_non_finite_poses_stop_the_run_and_keep_the_finite_poses(models: Path, tmp_path: Path) -> None:
    seq = tmp_path / "seq"
    seq.mkdir()
    for i in range(8):
        value = 0 if i == 5 else 200  # frame 5 is dark: the window centred on it gives NaN
        cv2.imwrite(str(seq / f"{i:06d}.png"), np.full((H, W, 3), value, np.uint8))
    out = tmp_path / "out"
    res = CliRunner().invoke(infer_main, ["odometry", str(seq), "--out", str(out), "--model", str(models),
                                          "--method", "network"])  # every step from the pose network
    assert res.exit_code == 2, res.output
    errors = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "non-finite" in errors[0] and "frames 4..6" in errors[0], res.output
    assert "pose.onnx" in errors[0]
    poses = read_kitti_poses(out / "poses_kitti.txt.partial")  # frames 0..5 were known before the bad window
    assert len(poses) == 6 and np.isfinite(poses).all()
    np.testing.assert_allclose(poses[:, 2, 3], STEP_M * np.arange(6), atol=1e-9)  # camera centres, forward
    assert not (out / "poses_kitti.txt").exists() and "stopped early: the poses of the first 6 frames" in res.output
    text = (out / "poses_kitti.txt.partial").read_text() + (out / "poses_tum.txt.partial").read_text()
    assert "nan" not in text.lower() and "inf" not in text.lower()
