"""Test-time mirroring: the edge blend, mirroring about the principal point, and both networks
averaged with their mirrored runs (real onnxruntime sessions of the tiny exported model)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest

from panning_frames import panning_frames as _frames
from undemon.errors import BadInputError
from undemon.runtime import DepthEstimator, ModelBundle
from undemon.runtime.mirror import mirror_about, mirror_blend
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.transforms import mean_transform, mirror_transform


def test_blend_takes_each_edge_from_one_map_and_the_mean_between() -> None:
    w = 201
    own, mirrored = np.full((4, w), 2.0, np.float32), np.full((4, w), 4.0, np.float32)
    out = mirror_blend(own, mirrored)
    x = np.linspace(0, 1, w)
    assert np.all(out[:, x <= 0.05] == 4.0)  # the left edge: the mirrored image's disparity only
    assert np.all(out[:, x >= 0.95] == 2.0)  # the right edge: the image's own
    np.testing.assert_allclose(out[:, (x >= 0.1) & (x <= 0.9)], 3.0)
    assert np.all(np.diff(out[0]) <= 1e-6)  # monotone ramps in between
    with pytest.raises(BadInputError):
        mirror_blend(own, mirrored[:, :-1])


def test_blend_commutes_with_mirroring() -> None:
    rng = np.random.default_rng(1)
    a, b = rng.uniform(0.01, 0.3, (2, 16, 64)).astype(np.float32)
    np.testing.assert_allclose(mirror_blend(b[:, ::-1], a[:, ::-1]), mirror_blend(a, b)[:, ::-1], atol=1e-7)


def test_mirror_about_the_centre_is_a_flip_and_about_cx_keeps_cx() -> None:
    frame = _frames(1, 8, 32)[0]
    np.testing.assert_allclose(mirror_about(frame, (32 - 1) / 2), frame[:, :, ::-1], atol=1e-6)
    hwc = np.ascontiguousarray(frame.transpose(1, 2, 0))
    np.testing.assert_allclose(mirror_about(hwc, 12.0, channels_last=True),
                               mirror_about(frame, 12.0).transpose(1, 2, 0))
    out = mirror_about(frame, 12.0)
    np.testing.assert_allclose(out[:, :, 12], frame[:, :, 12], atol=1e-6)  # the axis column stays
    np.testing.assert_allclose(out[:, :, 10], frame[:, :, 14], atol=1e-6)  # x -> 2 cx - x
    np.testing.assert_allclose(out[:, :, 24], frame[:, :, 0], atol=1e-6)
    np.testing.assert_allclose(out[:, :, 30], frame[:, :, 0], atol=1e-6)  # beyond the image: the edge repeated


def test_depth_mirror_average_is_the_blend_of_two_runs(tiny_model_dir: Path) -> None:
    # compared with onnxruntime fp32 below: pinned, as "auto" runs bf16 on a CPU with bf16
    bundle = ModelBundle.load(tiny_model_dir, need=("disp",), threads=1, backend="onnxruntime", precision="fp32")
    plain, mirrored = DepthEstimator(bundle), DepthEstimator(bundle, mirror_average=True)
    x = _frames(1)[0][None]
    sess = ort.InferenceSession(str(tiny_model_dir / "disp.onnx"), providers=["CPUExecutionProvider"])
    own = sess.run(["disp"], {"image": x})[0][0, 0]
    back = sess.run(["disp"], {"image": np.ascontiguousarray(x[..., ::-1])})[0][0, 0][:, ::-1]
    np.testing.assert_allclose(plain.run_network(x), own, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(mirrored.run_network(x), mirror_blend(own, back), rtol=1e-5, atol=1e-7)
    # mirroring the image mirrors the result
    flipped = mirrored.run_network(np.ascontiguousarray(x[..., ::-1]))
    np.testing.assert_allclose(flipped, mirrored.run_network(x)[:, ::-1], rtol=1e-4, atol=1e-6)


def test_pose_mirror_average_is_the_mean_with_the_mirrored_window(tiny_model_dir: Path) -> None:
    bundle = ModelBundle.load(tiny_model_dir, need=("pose",), threads=1)
    plain, averaged = PoseNetSource(bundle), PoseNetSource(bundle, mirror_average=True)
    images = [(255 * f.transpose(1, 2, 0)).astype(np.uint8) for f in _frames(plain.snippet)]
    window = [plain.prepare(image) for image in images]  # [3, H, W], or [H, W, 3] for OpenVINO
    cx = bundle.pose.metadata.camera.cx
    own = plain.relative_poses(window)
    back = mirror_transform(plain.relative_poses([mirror_about(f, cx, plain.channels_last) for f in window]))
    got = averaged.relative_poses(window)
    assert got.shape == own.shape
    for g, o, b in zip(got, own, back):
        np.testing.assert_allclose(g, mean_transform(np.stack([o, b])), atol=1e-9)
    assert not np.allclose(got, own, atol=1e-6)  # the mirrored run changes the estimate


def test_the_python_api_passes_both_options_on(tiny_model_dir: Path) -> None:
    from undemon.runtime.api import Model

    model = Model.load(tiny_model_dir, backend="onnxruntime", mirror_average=True, both_directions=True)
    image = (255 * _frames(1)[0].transpose(1, 2, 0)).astype(np.uint8)
    by_hand = DepthEstimator(ModelBundle.load(tiny_model_dir, need=("disp",), backend="onnxruntime"),
                             mirror_average=True)(image)
    np.testing.assert_allclose(model.depth(image).depth_m, by_hand.depth_m, rtol=1e-6)
    assert model.pose_source().mirror_average
    frames = [(255 * f.transpose(1, 2, 0)).astype(np.uint8) for f in _frames(6, seed=3)]
    from undemon.runtime.odometry import chain_trajectory

    expected = np.array(list(chain_trajectory(model.pose_source(), frames, both_directions=True)))
    np.testing.assert_allclose(model.odometry(frames, method="network").poses, expected, atol=1e-12)
