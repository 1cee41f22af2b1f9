"""The street scenes look like KITTI's residential drives: parked car-shaped vehicles of real
sizes on both sides 3-10 m away, trees, hedges and thin poles, ground shadows, lens effects that
change pixels but not depth, and the KITTI camera (1.65 m above the road, KITTI's intrinsics)."""

from __future__ import annotations

import numpy as np
import pytest

from undemon.data.synth import CAMERA_HEIGHT_M, make_sequence, synth_camera
from undemon.data.synth.kinds import CABIN, CAR, CROWN, HEDGE, POLE, SIGN, TRUNK, WHEEL
from undemon.data.synth.lens import Lens, apply_lens
from undemon.data.synth.render import render_view

H, W = 96, 320  # KITTI's aspect ratio, small


@pytest.fixture(scope="module")
def residential():
    """Two residential drives (the train preset's usual street) of 60 frames."""
    out = []
    for seed, index in ((0, 1), (3, 2), (1, 0), (2, 3)):
        seq = make_sequence(seed, index, 60, H, W, photos=False)
        if seq.scene.road.residential:
            out.append(seq)
    assert len(out) >= 2
    return out[:2]


def _car_groups(scene) -> list[np.ndarray]:
    """Footprint corners [4, 2] of each car body (the lower CAR block: its bottom is raised)."""
    body = (scene.kind == CAR) & (scene.ground_y - scene.y_bottom < 0.5)
    return [scene.corners[i] for i in np.flatnonzero(body)]


def test_cars_are_car_shaped_at_real_sizes(residential) -> None:
    for seq in residential:
        sc = seq.scene
        body = np.flatnonzero((sc.kind == CAR) & (sc.ground_y - sc.y_bottom < 0.5))
        assert body.size > 20
        edges = np.linalg.norm(np.roll(sc.corners[body], -1, axis=1) - sc.corners[body], axis=2)
        length, width = edges[:, [0, 2]].mean(axis=1), edges[:, [1, 3]].mean(axis=1)
        lift = sc.ground_y - sc.y_bottom[body]
        assert np.all((length >= 4.2 - 1e-6) & (length <= 5.1 + 1e-6))
        assert np.all((width >= 1.7 - 1e-6) & (width <= 2.0 + 1e-6))
        assert np.median(length) > 4.3 and np.median(length) < 4.8
        assert np.all((lift > 0.25) & (lift < 0.35))       # a body on wheels, not a box on the road
        # Each car: wheels (two axle blocks on the road), a cabin and a roof above the body.
        centres = sc.corners.mean(axis=1)
        for i in body[:10]:
            near = np.linalg.norm(centres - centres[i], axis=1) < 2.6
            assert np.sum(near & (sc.kind == WHEEL)) >= 2
            assert np.sum(near & (sc.kind == CABIN)) >= 1
            roof = near & (sc.kind == CAR) & (sc.y_top < sc.y_top[i] - 0.3)
            assert roof.any()
            height = sc.ground_y - sc.y_top[roof].min()
            assert 1.4 - 1e-6 <= height <= 2.0 + 1e-6


def test_parked_cars_on_both_sides_close_in_most_frames(residential) -> None:
    """Per frame: an exact-depth car pixel 3-10 m away in the left and in the right third of the image."""
    both = []
    for seq in residential:
        sc = seq.scene
        for i in range(0, seq.frames, 6):
            hits = render_view(sc, seq.trajectory.poses[i], seq.camera)[1]
            car = np.isin(hits.kind, (CAR, CABIN, WHEEL)) & (hits.depth > 3.0) & (hits.depth < 10.0)
            both.append(car[:, : W // 3].sum() > 20 and car[:, -W // 3:].sum() > 20)
    assert np.mean(both) > 0.6, both


def test_trees_hedges_and_thin_poles(residential) -> None:
    seq = residential[0]
    sc = seq.scene
    for kind in (TRUNK, CROWN, HEDGE, POLE, SIGN):
        assert np.sum(sc.kind == kind) > 5, kind
    # Thin structure: sign posts of 5-8 cm; in the image some pole is 1-2 px wide at 320 px width.
    edges = np.linalg.norm(np.roll(sc.corners, -1, axis=1) - sc.corners, axis=2)
    thin = (sc.kind == POLE) & (edges.max(axis=1) <= 0.08 + 1e-6)
    assert thin.sum() >= 3
    widths = []
    for i in range(0, seq.frames, 4):
        hits = render_view(sc, seq.trajectory.poses[i], seq.camera)[1]
        mask = np.isin(hits.obj, np.flatnonzero(thin))
        if mask.any():
            widths.append(int(mask.sum(axis=1).max()))
    assert widths and min(widths) <= 2
    # Foliage fills a good part of the view and the open sky is smaller than a street of old.
    fol, sky = [], []
    for i in range(0, seq.frames, 10):
        hits = render_view(sc, seq.trajectory.poses[i], seq.camera)[1]
        fol.append(np.isin(hits.kind, (CROWN, HEDGE, TRUNK)).mean())
        sky.append(np.isinf(hits.depth).mean())
    assert np.mean(fol) > 0.08 and np.mean(sky) < 0.25, (np.mean(fol), np.mean(sky))


def test_ground_shadows_darken_the_road_beside_cars(residential) -> None:
    """The shadow map is dark under cars and where their shadows fall, lit on open road."""
    sc = residential[0].scene
    shadow = sc.shadow
    assert shadow is not None
    centre = sc.corners[(sc.kind == WHEEL)].mean(axis=1)
    u, v = sc.uv.lookup(centre[:, 0], centre[:, 1])
    sun_under, sky_under = shadow.lookup(u, v)
    assert np.median(sun_under) < 0.2 and np.median(sky_under) < 0.6
    lane_u = np.linspace(20.0, 200.0, 200)
    lit, sky = shadow.lookup(lane_u, np.zeros_like(lane_u))  # the camera's own lane: mostly in the open
    assert np.mean(sky) > 0.9 and np.mean(lit) > 0.4
    assert 0.05 < (shadow.sun < 128).mean() < 0.9


def test_lens_effects_change_pixels_not_depth() -> None:
    plain = make_sequence(2, 0, 3, H, W, photos=False, lens=False)
    lensed = make_sequence(2, 0, 3, H, W, photos=False)
    a, b = plain.render(1), lensed.render(1)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.velodyne[:, :3], b.velodyne[:, :3])
    assert np.abs(a.left.astype(int) - b.left.astype(int)).mean() > 1.0
    rgb = np.random.default_rng(0).uniform(0.2, 0.6, (H, W, 3)).astype(np.float32)
    flat = np.full((H, W, 3), 0.4, np.float32)
    vign = apply_lens(flat, Lens(vignette=0.3, noise=(0.0, 0.0)), 1.0, np.random.default_rng(1))
    assert vign[H // 2, W // 2, 0] > vign[0, 0, 0] * 1.25                 # darker corners
    sharp = apply_lens(rgb, Lens(noise=(0.0, 0.0)), 1.0, np.random.default_rng(1)).astype(float)
    blurred = apply_lens(rgb, Lens(blur_px=5.0, noise=(0.0, 0.0)), 1.0, np.random.default_rng(1)).astype(float)
    assert np.abs(np.diff(blurred, axis=1)).mean() < 0.7 * np.abs(np.diff(sharp, axis=1)).mean()
    smooth = np.repeat(np.linspace(0.1, 0.7, W, dtype=np.float32)[None, :, None], H, axis=0).repeat(3, axis=2)
    smooth[:, W // 2:] *= 0.5  # an edge: JPEG rings next to it
    clean = apply_lens(smooth, Lens(noise=(0.0, 0.0)), 1.0, np.random.default_rng(1)).astype(float)
    jpeg = apply_lens(smooth, Lens(noise=(0.0, 0.0), jpeg=(40, 40)), 1.0, np.random.default_rng(1)).astype(float)
    assert 0.2 < np.abs(jpeg - clean).mean() < 5.0
    noisy = apply_lens(flat, Lens(noise=(3.0, 3.0)), 1.0, np.random.default_rng(1)).astype(float)
    assert 2.5 < noisy.std() < 5.0


def test_lens_differs_between_drives_and_is_deterministic() -> None:
    lenses = {make_sequence(0, i, 2, 16, 48, photos=False).lens for i in range(6)}
    assert len(lenses) == 6
    a = make_sequence(0, 3, 2, H, W, photos=False).render(1)
    b = make_sequence(0, 3, 2, H, W, photos=False).render(1)
    np.testing.assert_array_equal(a.left, b.left)
    np.testing.assert_array_equal(a.right, b.right)


def test_kitti_camera_height_and_field_of_view() -> None:
    cam = synth_camera(1242, 375)
    assert CAMERA_HEIGHT_M == 1.65
    fov = np.degrees(2 * np.arctan(1242 / 2 / cam.fx))
    assert abs(fov - 81.4) < 0.5                         # KITTI's colour cameras: ~81 degrees across
    seq = make_sequence(0, 0, 5, 24, 80, photos=False)
    assert np.allclose(seq.trajectory.poses[0][:3, 3], 0.0)
    assert seq.scene.ground_y == CAMERA_HEIGHT_M


def test_auto_exposure_brightens_shaded_streets_the_same_at_any_size() -> None:
    """Each drive's gain brings frame 0 to 70-115 grey levels (KITTI's frame: 89), whatever the image
    size; the auto exposure follows the scene later in the drive (metered every 20 frames)."""
    means = []
    for index in range(4):
        small = make_sequence(1, index, 2, 24, 80, photos=False)
        large = make_sequence(1, index, 2, 60, 200, photos=False)
        np.testing.assert_allclose(small.exposures, large.exposures)
        means.append(float(make_sequence(1, index, 1, 48, 160, photos=False, lens=False).render(0).left.mean()))
    assert all(50.0 < m < 130.0 for m in means), means
    seq = make_sequence(0, 2, 61, 48, 160, photos=False, lens=False)
    lighting = np.asarray(seq.scene.lighting.exposure(seq.trajectory.times))
    gain = seq.exposures / lighting
    assert np.ptp(gain[:20]) < 1e-9 and np.ptp(gain) > 0.05      # constant until the second metering
    late = [float(seq.render(i).left.mean() / lighting[i]) for i in (35, 55)]
    assert all(45.0 < m < 140.0 for m in late), late
