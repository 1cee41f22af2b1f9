"""Test-time centring of the principal point: the shift and the pose source."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from panning_frames import panning_frames as _frames
from undemon.camera import Camera
from undemon.runtime import ModelBundle
from undemon.runtime.centring import centring_shift, shift_columns
from undemon.runtime.motion import PoseNetSource


def test_shift_moves_columns_and_repeats_the_edge() -> None:
    frame = _frames(1, h=4, w=12)[0]
    right = shift_columns(frame, 3.0)
    np.testing.assert_allclose(right[..., 3:], frame[..., :-3], atol=1e-6)
    np.testing.assert_allclose(right[..., :3], np.repeat(frame[..., :1], 3, axis=-1), atol=1e-6)
    left = shift_columns(frame, -2.0)
    np.testing.assert_allclose(left[..., :-2], frame[..., 2:], atol=1e-6)
    half = shift_columns(frame, 0.5)  # linear interpolation between neighbours
    np.testing.assert_allclose(half[..., 1:], 0.5 * (frame[..., 1:] + frame[..., :-1]), atol=1e-6)
    hwc = shift_columns(frame.transpose(1, 2, 0), 0.5, channels_last=True)
    np.testing.assert_allclose(hwc, half.transpose(1, 2, 0), atol=1e-6)


def test_the_shift_puts_the_principal_point_on_the_centre() -> None:
    cam = Camera(148.7, 246.3, 125.24, 58.7, 256, 128)
    assert abs(centring_shift(cam) - 2.26) < 1e-9
    assert centring_shift(Camera(100.0, 100.0, 127.5, 63.5, 256, 128)) == 0.0


def test_pose_source_runs_the_network_on_shifted_frames(tiny_model_dir: Path) -> None:
    """The motions of the shifted frames come back as the network gives them: a shift keeps every
    pixel's ray, so there is no turn to undo."""
    bundle = ModelBundle.load(tiny_model_dir, need=("pose",), threads=1)
    plain = PoseNetSource(bundle)
    centred = PoseNetSource(bundle, centre_principal_point=True)
    images = [(255 * f.transpose(1, 2, 0)).astype(np.uint8) for f in _frames(plain.snippet)]
    window = [plain.prepare(image) for image in images]
    dx = centring_shift(bundle.pose.metadata.camera)
    assert dx != 0.0
    by_hand = plain.relative_poses([shift_columns(f, dx, plain.channels_last) for f in window])
    got = centred.relative_poses(window)
    np.testing.assert_allclose(got, by_hand, atol=1e-9)
    assert not np.allclose(got, plain.relative_poses(window), atol=1e-6)


def test_the_python_api_and_the_cli_pass_the_option_on(tiny_model_dir: Path, tmp_path: Path) -> None:
    from click.testing import CliRunner

    from undemon.cli.infer import main
    from undemon.formats.poses import read_kitti_poses
    from undemon.runtime.api import Model
    from undemon.runtime.odometry import chain_trajectory

    model = Model.load(tiny_model_dir, backend="onnxruntime", centre_principal_point=True)
    assert model.pose_source().centre_principal_point
    frames = [(255 * f.transpose(1, 2, 0)).astype(np.uint8) for f in _frames(5, seed=3)]
    expected = np.array(list(chain_trajectory(model.pose_source(), frames)))
    np.testing.assert_allclose(model.odometry(frames, method="network").poses, expected, atol=1e-12)
    folder = tmp_path / "frames"
    folder.mkdir()
    import cv2
    for i, frame in enumerate(frames):
        cv2.imwrite(str(folder / f"{i:06d}.png"), frame[..., ::-1])
    res = CliRunner().invoke(main, ["odometry", str(folder), "--out", str(tmp_path / "out"), "--model",
                                    str(tiny_model_dir), "--backend", "onnxruntime", "--centre-principal-point",
                                    "--method", "network"])
    assert res.exit_code == 0, res.output
    np.testing.assert_allclose(read_kitti_poses(tmp_path / "out" / "poses_kitti.txt"), expected, atol=1e-5)


def test_a_network_trained_with_the_principal_point_flip_is_not_centred(tiny_checkpoint: Path, tiny_model_dir: Path,
                                                                         tmp_path: Path) -> None:
    import torch
    from click.testing import CliRunner

    from undemon.cli.infer import main
    from undemon.export import export_checkpoint
    from undemon.train.checkpoint import load_checkpoint

    state = load_checkpoint(tiny_checkpoint)
    state["config"]["flip_about"] = "principal-point"
    torch.save(state, tmp_path / "pp.pt")
    export_checkpoint(tmp_path / "pp.pt", tmp_path / "pp")
    bundle = ModelBundle.load(tmp_path / "pp", need=("pose",), threads=1)
    assert bundle.pose.metadata.flip_about == "principal-point"
    assert ModelBundle.load(tiny_model_dir, need=("pose",), threads=1).pose.metadata.flip_about == "centre"
    plain, asked = PoseNetSource(bundle), PoseNetSource(bundle, centre_principal_point=True)
    assert not asked.centre_principal_point and PoseNetSource(ModelBundle.load(tiny_model_dir, need=("pose",)),
                                                              centre_principal_point=True).centre_principal_point
    window = [plain.prepare((255 * f.transpose(1, 2, 0)).astype(np.uint8)) for f in _frames(plain.snippet)]
    np.testing.assert_array_equal(asked.relative_poses(window), plain.relative_poses(window))
    folder = tmp_path / "frames"
    folder.mkdir()
    import cv2
    for i, f in enumerate(_frames(4, seed=2)):
        cv2.imwrite(str(folder / f"{i:06d}.png"), (255 * f.transpose(1, 2, 0)).astype(np.uint8))
    res = CliRunner().invoke(main, ["odometry", str(folder), "--out", str(tmp_path / "out"), "--model",
                                    str(tmp_path / "pp"), "--centre-principal-point"])
    assert res.exit_code == 0, res.output
    assert "trained with the flip about the principal point" in res.output
