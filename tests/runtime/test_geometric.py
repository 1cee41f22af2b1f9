"""Geometric odometry (``undemon.runtime.geometric``) on rendered frames with real cv2 and real
onnxruntime sessions of the bundled model: exact depth gives the drive, a pure rotation gives
that rotation, a standstill gives no motion, textureless frames fall back (counted), and grey
frames give colour frames' answer."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from undemon.camera import Camera
from undemon.data.synth import make_sequence
from undemon.disparity import disparity_px_from_depth
from undemon.eval.pose_metrics import evaluate_trajectory
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.geometric import GeometricOdometry
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.odometer import DepthOdometer
from undemon.runtime.transforms import euler_to_matrix, invert_transform

BASELINE = 0.54  # the synthetic rig's (m)
FRAMES = 130     # about 105 m at 96x192: long enough for the KITTI devkit's 100 m segments


@pytest.fixture(scope="module")
def bundle() -> ModelBundle:
    return ModelBundle.load(None, backend="onnxruntime", precision="fp32")


Drive = tuple[list, Camera, np.ndarray]


def _render(frames: int) -> Drive:
    """(rendered frames with exact depth, camera, ground-truth camera-to-world poses [N, 4, 4])."""
    seq = make_sequence(seed=0, index=0, frames=frames, height=96, width=192, preset="heldout")
    return [seq.render(i) for i in range(frames)], seq.camera, seq.trajectory.poses


@pytest.fixture(scope="module")
def drive() -> Drive:
    """The whole drive (about 11 s to render on 2 shared cores)."""
    return _render(FRAMES)


@pytest.fixture(scope="module")
def short_drive() -> Drive:
    """A 30-frame drive of the same generator seed (2-3 s to render)."""
    return _render(30)


def _exact_disparity(depth: np.ndarray, camera: Camera) -> np.ndarray:
    """The exact depth as the depth network's output: disparity in fractions of the width (NaN: sky)."""
    return disparity_px_from_depth(depth, camera.fx, BASELINE) / camera.width


def _run(odo: GeometricOdometry, frames: list[np.ndarray], disparities: list[np.ndarray], camera: Camera) -> np.ndarray:
    poses = [p for f, d in zip(frames, disparities) for p in odo.push(f, d, camera, BASELINE)]
    return np.stack(poses + odo.finish())


@pytest.mark.slow  # the drive's rendering
def test_exact_depth_gives_the_drive_within_1_5_percent(drive: Drive, bundle: ModelBundle) -> None:
    frames, camera, gt = drive
    odo = GeometricOdometry(PoseNetSource(bundle))
    P = _run(odo, [f.left for f in frames], [_exact_disparity(f.depth, camera) for f in frames], camera)
    m = evaluate_trajectory(gt, P, 3)
    assert m["t_err_pct"] <= 1.5, m
    assert abs(m["length_ratio"] - 1) < 0.02, m
    assert odo.counts["geometric"] >= FRAMES - 3, odo.counts


def test_a_pure_rotation_gives_that_rotation_and_no_translation(short_drive: Drive, bundle: ModelBundle) -> None:
    frames, camera, _ = short_drive
    first, K = frames[0], camera.matrix
    R = euler_to_matrix(np.radians([0.3, 1.5, 0.2]))  # T_{t->t+1} of each step: rotation only
    images, rot = [first.left], np.eye(3)
    for _ in range(3):
        rot = R @ rot
        H = K @ rot @ np.linalg.inv(K)  # a point's pixel in frame 0 -> its pixel after the rotation
        images.append(cv2.warpPerspective(first.left, H, (camera.width, camera.height), flags=cv2.INTER_LINEAR))
    # a pure rotation's flow does not depend on the depth: frame 0's depth serves every frame
    disparity = _exact_disparity(first.depth, camera)
    odo = GeometricOdometry(PoseNetSource(bundle))
    P = _run(odo, images, [disparity] * len(images), camera)
    step = invert_transform(P[1]) @ P[0]
    angle = np.degrees(np.arccos(np.clip((np.trace(step[:3, :3] @ R.T) - 1) / 2, -1, 1)))
    assert angle < 0.1, angle
    assert np.linalg.norm(step[:3, 3]) < 0.05, step
    assert odo.counts["geometric"] >= 2, odo.counts


def test_a_standstill_gives_no_motion(short_drive: Drive, bundle: ModelBundle) -> None:
    frames, camera, _ = short_drive
    f = frames[10]
    odo = GeometricOdometry(PoseNetSource(bundle))
    P = _run(odo, [f.left] * 5, [_exact_disparity(f.depth, camera)] * 5, camera)
    assert odo.counts["geometric"] == 4, odo.counts
    np.testing.assert_allclose(P, np.broadcast_to(np.eye(4), P.shape), atol=1e-4)


@pytest.mark.parametrize("fallback", ["network", "previous"])
def test_textureless_frames_fall_back_and_say_so(fallback: str, bundle: ModelBundle) -> None:
    camera = Camera(150.0, 150.0, 96.0, 48.0, 192, 96, "test")
    grey = np.full((96, 192, 3), 128, np.uint8)
    odo = GeometricOdometry(PoseNetSource(bundle), fallback=fallback)
    P = _run(odo, [grey] * 4, [np.full((96, 192), 0.05, np.float32)] * 4, camera)
    assert len(P) == 4 and np.isfinite(P).all()
    assert odo.counts == {"corners": 3}, odo.counts
    name = "pose network" if fallback == "network" else "previous step repeated"
    assert odo.summary() == f"steps: geometric 0, {name} 3 (too few tracked corners with a depth: 3)"
    if fallback == "previous":  # no step measured before: identity
        np.testing.assert_allclose(P, np.broadcast_to(np.eye(4), P.shape))


def test_grey_frames_give_the_answer_of_colour_frames(short_drive: Drive, bundle: ModelBundle) -> None:
    """The depth network runs on both (grey replicated to RGB): the tracks are the same, the depth
    differs a little, so the trajectories agree within 5% of the path (stated tolerance)."""
    frames, camera, _ = short_drive
    colour = [f.left for f in frames[:30]]
    grey = [cv2.cvtColor(f, cv2.COLOR_RGB2GRAY) for f in colour]
    answers = []
    for images in (colour, grey):
        odo = DepthOdometer(PoseNetSource(bundle), DepthEstimator(bundle), "auto", camera)
        answers.append(np.stack([p for f in images for p in odo.push(f)] + odo.finish()))
    a, b = (x[:, :3, 3] for x in answers)
    length = np.linalg.norm(np.diff(a, axis=0), axis=1).sum()
    assert length > 5
    assert np.abs(a - b).max() < 0.05 * length, (np.abs(a - b).max(), length)


def test_pipelined_gives_the_same_poses_one_push_later(short_drive: Drive, bundle: ModelBundle) -> None:
    frames, camera, _ = short_drive
    images = [f.left for f in frames[:12]]
    disparities = [_exact_disparity(f.depth, camera) for f in frames[:12]]
    plain = GeometricOdometry(PoseNetSource(bundle))
    pipelined = GeometricOdometry(PoseNetSource(bundle), pipelined=True)
    got = {False: [], True: []}
    for image, disparity in zip(images, disparities):
        a = plain.push(image, disparity, camera, BASELINE)
        b = pipelined.push(image, disparity, camera, BASELINE)
        if len(got[False]) >= 3:  # once the first window is complete: one pose a push, one push later
            assert len(a) == 1 and len(b) == 1
        got[False] += a
        got[True] += b
    assert plain.finish() == [] and len(pipelined.finish()) == 1
    np.testing.assert_allclose(np.stack(got[True]), np.stack(got[False])[:len(got[True])], atol=1e-12)
