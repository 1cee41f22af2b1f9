"""The synthetic renderer: exact depth, stereo photo-consistency, texture, trajectory."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from undemon.data.synth import BASELINE_M, CAMERA_HEIGHT_M, make_sequence, render_frame, synth_camera
from undemon.data.synth.render import render_view, right_pose
from undemon.data.synth.scene import GROUND, SKY
from undemon.data.synth.trace import trace

H, W = 128, 256


@pytest.fixture(scope="module")
def seq():
    return make_sequence(seed=7, index=0, frames=40, height=H, width=W)


def _bilinear_row(img: np.ndarray, y: np.ndarray, x: np.ndarray) -> np.ndarray:
    x0 = np.floor(x).astype(int)
    w = (x - x0)[:, None]
    return img[y, x0] * (1 - w) + img[y, x0 + 1] * w


def test_intrinsics_scaled_from_kitti() -> None:
    cam = synth_camera(512, 256)
    assert cam.fx == pytest.approx(721.5377 * 512 / 1242) and cam.fy == pytest.approx(721.5377 * 256 / 375)
    # pixel centres at integer coordinates (undemon.camera): c' = (c + 0.5) * s - 0.5
    assert cam.cx == pytest.approx(610.0593 * 512 / 1242 - 0.5) and cam.cy == pytest.approx(173.354 * 256 / 375 - 0.5)


def test_scaled_camera_renders_the_resized_image(seq) -> None:
    """One pixel convention for renderer, resize and intrinsics: a 2x2-supersampled render with the
    camera scaled to half size is the area-resized full-size render, sample for sample."""
    from undemon.camera import Camera
    from undemon.preprocess import resize

    big = seq.camera
    small = big.scaled(W // 2, H // 2)
    pose = seq.trajectory.poses[5]
    full, _, _ = render_view(seq.scene, pose, big, 1, blur_sigma=0.0)
    half, _, _ = render_view(seq.scene, pose, small, 2, blur_sigma=0.0)
    resized = resize(full.astype(np.float32), W // 2, H // 2)
    assert np.abs(half - resized).max() < 1e-4
    # the former rule (cx * s, a quarter pixel off at half size) does not reproduce it
    old = Camera(small.fx, small.fy, big.cx * 0.5, big.cy * 0.5, W // 2, H // 2)
    shifted, _, _ = render_view(seq.scene, pose, old, 2, blur_sigma=0.0)
    assert np.abs(shifted - resized).mean() > 20 * np.abs(half - resized).mean() + 1e-3


def test_stereo_photo_consistency(seq) -> None:
    """left[x] ~ right[x - fx b / Z] where both cameras see the same surface; a wrong shift is worse."""
    cam = seq.camera
    pose = seq.trajectory.poses[10]
    left, right, depth = render_frame(seq.scene, pose, cam, noise_seed=None)
    right_depth = render_view(seq.scene, right_pose(pose), cam)[1].depth
    ys, xs = np.nonzero(np.isfinite(depth) & (depth < 60.0))
    disp = cam.fx * BASELINE_M / depth[ys, xs]
    xr = xs - disp
    inside = (xr >= 1) & (xr <= W - 3) & (xs > 2) & (xs < W - 3) & (ys > 2) & (ys < H - 3)
    ys, xs, xr, disp = ys[inside], xs[inside], xr[inside], disp[inside]
    # Visible in both views: the right camera's depth at the matched pixel agrees.
    zr = _bilinear_row(right_depth[..., None], ys, xr)[:, 0]
    both = np.abs(zr - depth[ys, xs]) < 0.02 * depth[ys, xs]
    assert both.mean() > 0.8
    ys, xs, xr = ys[both], xs[both], xr[both]
    L = left.astype(np.float64)[ys, xs]
    R = right.astype(np.float64)
    err = np.abs(L - _bilinear_row(R, ys, xr)).mean(axis=1)
    err_wrong = np.abs(L - _bilinear_row(R, ys, np.clip(xr + 3.0, 0, W - 2))).mean(axis=1)
    assert np.median(err) < 3.0, np.median(err)
    assert np.mean(err) < 6.0, np.mean(err)
    assert np.mean(err_wrong) > 1.5 * np.mean(err)


def test_images_are_textured(seq) -> None:
    """No flat colours: many pixels have a horizontal gradient even without sensor noise."""
    for i in (5, 25):
        left = render_frame(seq.scene, seq.trajectory.poses[i], seq.camera)[0].astype(np.float64).mean(axis=2)
        gx = np.abs(np.diff(left, axis=1))
        assert (gx > 1.0).mean() > 0.3
        assert left.std() > 20.0


def test_depth_is_exact_first_hit(seq) -> None:
    """Ground pixels lie on the road plane; solid hits lie on their prism's boundary, nothing in front.

    At the frame with the largest pitch + roll of the drive (the tracer is exact for any rotation).
    """
    cam = seq.camera
    tilt = np.abs(seq.trajectory.pitch) + np.abs(seq.trajectory.roll)
    pose = seq.trajectory.poses[int(np.argmax(tilt))]
    assert np.degrees(tilt.max()) > 0.2
    hits = trace(seq.scene, pose, cam.fx, cam.fy, cam.cx, cam.cy, np.arange(W, dtype=float), np.arange(H, dtype=float))
    scene = seq.scene
    ground = np.flatnonzero(hits.kind.ravel() == GROUND)
    assert ground.size > 0.1 * H * W  # enough road to check (parked cars and hedges hide much of it)
    np.testing.assert_allclose(hits.point(ground)[:, 1], CAMERA_HEIGHT_M, atol=1e-9)
    sky = hits.kind == SKY
    assert np.all(np.isinf(hits.depth[sky])) and np.all(np.isfinite(hits.depth[~sky]))
    assert np.all(hits.rays[..., 1][sky] <= 0)  # only upward rays see the sky
    rng = np.random.default_rng(0)
    solid = np.flatnonzero(hits.kind.ravel() > 0)
    pick = rng.choice(solid, 60, replace=False)
    pts = hits.point(pick)
    obj = hits.obj.ravel()[pick]
    inside_hit = _inside(scene, pts, tol=1e-6)[np.arange(pick.size), obj]
    assert inside_hit.all()
    # Points strictly in front of each hit along its ray are outside every prism and above the road.
    fractions = np.linspace(0.02, 0.995, 150)
    ray = hits.ray(pick)
    depth = hits.depth.ravel()[pick]
    for f in fractions[::1]:
        before = hits.origin + (f * depth)[:, None] * ray
        assert not _inside(scene, before, tol=-1e-6).any()
        assert np.all(before[:, 1] < CAMERA_HEIGHT_M)


def _inside(scene, pts: np.ndarray, tol: float) -> np.ndarray:
    """[n, N] point-in-prism test (tol > 0: boundary counts as inside)."""
    rel = pts[:, None, None, [0, 2]] - scene.corners[None]                    # [n, N, 4, 2]
    side = np.einsum("pnec,nec->pne", rel, scene.normals)
    in_foot = (side <= tol).all(axis=2)
    y = pts[:, 1][:, None]
    return in_foot & (y >= scene.y_top[None] - tol) & (y <= scene.y_bottom[None] + tol)


def test_trajectory_is_rigid_and_bounded(seq) -> None:
    poses = seq.trajectory.poses
    np.testing.assert_array_equal(poses[0], np.eye(4))
    rel = np.linalg.inv(poses[:-1]) @ poses[1:]
    step = np.linalg.norm(rel[:, :3, 3], axis=1)
    assert np.all(step <= 2.0 + 1e-9)                  # at most 20 m/s at 10 Hz (train preset)
    yaw = np.degrees(np.arctan2(rel[:, 0, 2], rel[:, 0, 0]))
    assert np.abs(yaw).max() < 8.0
    assert np.all(rel[:, 2, 3] > -1e-9)                # never backwards
    np.testing.assert_allclose(step, np.abs(np.diff(seq.trajectory.u)), rtol=0.05, atol=0.02)
    R = poses[:, :3, :3]
    np.testing.assert_allclose(R @ R.transpose(0, 2, 1), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_render_frame_deterministic_and_any_rotation(seq) -> None:
    pose = seq.trajectory.poses[3]
    a = render_frame(seq.scene, pose, seq.camera, noise_seed=1)
    b = render_frame(seq.scene, pose, seq.camera, noise_seed=1)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert a[0].shape == (H, W, 3) and a[0].dtype == np.uint8 and a[2].dtype == np.float32
    again = make_sequence(seed=7, index=0, frames=40, height=H, width=W).render(3)
    np.testing.assert_array_equal(again.left, seq.render(3).left)
    other = make_sequence(seed=8, index=0, frames=40, height=H, width=W).render(3)
    assert not np.array_equal(other.left, again.left)
    # A strongly pitched and rolled camera renders too; its road pixels lie on the road plane.
    tilted = pose.copy()
    c, s = np.cos(0.1), np.sin(0.1)
    tilted[:3, :3] = tilted[:3, :3] @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ np.array(
        [[c, -s, 0], [s, c, 0], [0, 0, 1]])
    cam = seq.camera
    hits = trace(seq.scene, tilted, cam.fx, cam.fy, cam.cx, cam.cy, np.arange(W, dtype=float), np.arange(H,
                                                                                                         dtype=float))
    ground = np.flatnonzero(hits.kind.ravel() == GROUND)
    assert ground.size > 0.05 * H * W
    np.testing.assert_allclose(hits.point(ground)[:, 1], CAMERA_HEIGHT_M, atol=1e-9)
    assert not np.array_equal(render_frame(seq.scene, tilted, cam)[2], a[2])


def test_supersampling_keeps_depth_and_changes_little(seq) -> None:
    pose = seq.trajectory.poses[1]
    rgb1, hits1, _ = render_view(seq.scene, pose, seq.camera, supersample=1)
    rgb2, hits2, _ = render_view(seq.scene, pose, seq.camera, supersample=2)
    np.testing.assert_array_equal(hits1.depth, hits2.depth)
    assert np.abs(rgb1 - rgb2).mean() < 0.03


def test_synth_and_formats_do_not_import_torch() -> None:
    code = "import sys, undemon.data.synth, undemon.formats; sys.exit(1 if 'torch' in sys.modules else 0)"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
