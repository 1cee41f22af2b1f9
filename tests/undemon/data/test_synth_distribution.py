"""The synthetic drives' distribution: stops and speed changes, both turn signs, pitch and roll,
exposure jumps, photographic textures, near obstacles, and presets with disjoint random streams."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from undemon.data.synth import BASELINE_M, make_sequence
from undemon.data.synth.path import make_street, make_trajectory
from undemon.data.synth.presets import PRESETS, get_preset
from undemon.data.synth.scene import BOX, CAR, WALL
from undemon.errors import BadInputError

FRAMES = 200


def _steps(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rel = np.linalg.inv(poses[:-1]) @ poses[1:]
    return np.linalg.norm(rel[:, :3, 3], axis=1), np.degrees(np.arctan2(rel[:, 0, 2], rel[:, 0, 0]))


@pytest.fixture(scope="module")
def drives():
    """Trajectories of 6 train drives of 200 frames (no rendering: cheap)."""
    out = []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        street = make_street(rng, 700.0)
        out.append(make_trajectory(rng, street, FRAMES, "train", lane_width=3.3, lanes=2))
    return out


def test_speeds_cover_stops_to_two_metres_a_frame(drives) -> None:
    all_steps = np.concatenate([_steps(t.poses)[0] for t in drives])
    assert all_steps.max() <= 2.0 + 1e-9 and all_steps.max() > 1.6
    # Stops: the speed is exactly 0; the camera moves by millimetres at most (suspension settling).
    assert (np.concatenate([t.speed for t in drives]) == 0.0).mean() > 0.02
    assert (all_steps < 0.01).mean() > 0.02
    with_stop = [t for t in drives if (_steps(t.poses)[0] < 0.01).any()]
    assert len(with_stop) >= 2
    for t in with_stop:  # a drive that stops also starts again and changes speed a lot
        step = _steps(t.poses)[0]
        stop = int(np.flatnonzero(step < 0.01)[0])
        assert step[stop:].max() > 0.3 or step[:stop].max() > 0.3
        assert step.std() > 0.25
    # The step is not a constant a prior could learn: its spread within a drive is large.
    assert np.median([_steps(t.poses)[0].std() for t in drives]) > 0.3


def test_turns_of_both_signs_and_sharp_curves(drives) -> None:
    yaw = np.concatenate([_steps(t.poses)[1] for t in drives])
    assert yaw.max() > 1.0 and yaw.min() < -1.0
    assert np.abs(yaw).max() > 2.0


def test_pitch_and_roll_from_bumps_are_in_the_poses(drives) -> None:
    for t in drives[:3]:
        R = t.poses[:, :3, :3]
        # Camera pitch / roll = the tilt of its y axis (down) away from the world vertical.
        tilt = np.degrees(np.arccos(np.clip(R[:, 1, 1], -1, 1)))
        assert tilt.max() > 0.2 and tilt.max() < 5.0
        assert np.abs(t.pitch).max() > np.deg2rad(0.1) and np.abs(t.roll).max() > np.deg2rad(0.1)
        np.testing.assert_allclose(R[0], np.eye(3))


def test_exposure_changes_between_frames_same_for_the_stereo_pair() -> None:
    seq = make_sequence(seed=2, index=0, frames=FRAMES, height=32, width=64)
    e = seq.exposures
    assert e.max() / e.min() > 1.2                               # jumps, not only a slow drift
    assert np.abs(np.diff(e)).max() > 0.05                       # some within a few frames
    # Both cameras of one instant share the gain: a frame's left and right images have the same
    # brightness up to parallax, while frames across a jump differ by it.
    i = int(np.argmax(np.abs(np.diff(e))))
    a, b = seq.render(i), seq.render(i + 1)
    # Compare each left pixel with the right pixel that sees the same point (x - fx b / Z; the
    # sky at the same x): the close parked cars shift by up to a tenth of this small image.
    ys, xs = np.nonzero(np.ones_like(a.depth, bool))
    z = a.depth[ys, xs]
    xr = np.round(xs - np.where(np.isfinite(z), seq.camera.fx * BASELINE_M / z, 0.0)).astype(int)
    ok = xr >= 0
    matched = a.left[ys[ok], xs[ok]].astype(float).mean() / a.right[ys[ok], xr[ok]].astype(float).mean()
    assert abs(matched - 1) < 0.06
    assert abs(b.left.mean() / a.left.mean() - e[i + 1] / e[i]) < 0.5 * abs(e[i + 1] / e[i] - 1) + 0.03


def test_photographic_textures_are_loaded_and_used() -> None:
    seq = make_sequence(seed=0, index=0, frames=2, height=64, width=128)
    assert seq.scene.photos == get_preset("train").photo_textures
    from undemon.data.synth.photo import load
    brick = load("brick")
    assert brick.levels[0].shape == (512, 512, 3) and brick.levels[0].dtype == np.float32
    used = seq.scene.params[:, 12]
    assert (used >= 0).mean() > 0.05
    plain = make_sequence(seed=0, index=0, frames=2, height=64, width=128, photos=False)
    assert plain.scene.photos == ()
    assert not np.array_equal(seq.render(0).left, plain.render(0).left)
    np.testing.assert_array_equal(seq.render(0).depth, plain.render(0).depth)  # same geometry


def test_heldout_wide_textures_differ_from_train() -> None:
    assert not set(PRESETS["train"].photo_textures) & set(PRESETS["heldout-wide"].photo_textures)
    assert PRESETS["heldout-wide"].max_speed > PRESETS["train"].max_speed
    assert PRESETS["heldout-wide"].lane_width[0] > PRESETS["train"].lane_width[0] + 0.5
    with pytest.raises(BadInputError, match="unknown preset"):
        get_preset("kitti")


def test_presets_use_disjoint_random_streams() -> None:
    a = make_sequence(seed=0, index=0, frames=30, height=32, width=64, preset="train")
    b = make_sequence(seed=0, index=0, frames=30, height=32, width=64, preset="heldout")
    c = make_sequence(seed=0, index=0, frames=30, height=32, width=64, preset="heldout-wide")
    assert not np.allclose(a.trajectory.poses, b.trajectory.poses)
    assert not np.allclose(b.trajectory.poses[:, :3, 3], c.trajectory.poses[:, :3, 3])
    assert c.scene.road.lane_width >= 3.6 and c.scene.road.lanes >= 2


def test_sensor_noise_is_salted_by_the_preset() -> None:
    """Held-out drive k must not share its per-frame noise (and velodyne dropout) with training drive k."""
    import dataclasses

    held = make_sequence(seed=0, index=0, frames=2, height=32, width=64, preset="heldout", photos=False)
    assert held.stream == get_preset("heldout").stream != get_preset("train").stream
    as_train = dataclasses.replace(held, stream=get_preset("train").stream)  # same scene, train's noise stream
    a, b = held.render(0), as_train.render(0)
    np.testing.assert_array_equal(a.depth, b.depth)  # the scene itself is the same
    noise_diff = np.abs(a.left.astype(int) - b.left.astype(int))
    assert noise_diff.mean() > 0.5  # the noise draws differ across the image
    np.testing.assert_array_equal(held.render(0).left, a.left)  # and each preset's draw is reproducible


@pytest.mark.slow
def test_obstacles_on_the_road_come_close_but_clear_the_path() -> None:
    near, count = 0, 0
    for seed in range(4):
        seq = make_sequence(seed=seed, index=0, frames=FRAMES, height=32, width=64)
        scene, traj = seq.scene, seq.trajectory
        centre = scene.corners.mean(axis=1)
        u, v = scene.uv.lookup(centre[:, 0], centre[:, 1])
        on_road = np.isin(scene.kind, [CAR, BOX, WALL]) & (v > scene.road.curb_left) & (v < scene.road.curb_right)
        on_road &= np.abs(v - traj.lateral(u)) > 1.0
        count += int(on_road.sum())
        # Camera-frame positions of the obstacles at every frame: some are 2-8 m ahead within 4 m laterally.
        pts = np.c_[centre[on_road, 0], np.zeros(on_road.sum()), centre[on_road, 1], np.ones(on_road.sum())]
        cam = np.linalg.inv(traj.poses) @ pts.T                        # [N, 4, M]
        ahead = (cam[:, 2] > 2.0) & (cam[:, 2] < 8.0) & (np.abs(cam[:, 0]) < 4.0)
        near += int(ahead.any(axis=1).sum())
        # The path keeps clear: the camera never passes within 1.9 m (laterally) of an obstacle centre.
        assert np.all(np.abs(v[on_road][None, :] - traj.lateral(traj.u)[:, None])[
            np.abs(u[on_road][None, :] - traj.u[:, None]) < 0.5] > 1.9 - 0.3 - 1e-6)
    assert count > 10 and near > 5


def test_missing_scikit_image_is_a_one_line_error(tmp_path) -> None:
    code = ("import sys; sys.modules['skimage'] = None\n"
            "from undemon.cli.synth import main\n"
            f"main([{str(tmp_path / 'o')!r}, '--frames', '1', '--sequences', '1', '--height', '16', '--width', '32'])")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1].startswith("error: photographic textures need scikit-image")
    assert "Traceback" not in proc.stderr
    ok = subprocess.run([sys.executable, "-c", code.replace("'--width', '32'", "'--width', '32', '--textures', "
                                                            "'procedural'")], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
