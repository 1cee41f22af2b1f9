"""The street types of KITTI's raw drives: city, road, traffic, the KITTI mix and their held-out twins."""

from __future__ import annotations

import dataclasses
from collections import Counter
from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.data.synth import generate, make_sequence, people, vehicles
from undemon.data.synth.bridges import cover_gain
from undemon.data.synth.kinds import AWNING, BRIDGE, PERSON, POLE, RAIL, SIGNAL
from undemon.data.synth.presets import MIX_SHARES, PRESETS, drive_settings, drive_type, get_preset
from undemon.data.synth.render import render_view
from undemon.data.synth.sequence import drive_layout
from undemon.data.synth.street_parts import _Builder, footprint_distance
from undemon.data.synth.traffic import lead_track
from undemon.errors import BadInputError
from undemon.formats.depth_png import encode_png16

NEW = ("city", "road", "traffic", "kitti-mix")
TWINS = {p: f"heldout-{p}" for p in NEW}


@pytest.mark.parametrize("preset", NEW + tuple(TWINS.values()))
def test_new_presets_render_and_are_deterministic(preset: str) -> None:
    a = make_sequence(0, 1, 3, 32, 96, preset=preset, photos=False)
    b = make_sequence(0, 1, 3, 32, 96, preset=preset, photos=False)
    fa, fb = a.render(2), b.render(2)
    np.testing.assert_array_equal(fa.left, fb.left)
    np.testing.assert_array_equal(fa.depth, fb.depth)
    assert fa.left.std() > 5 and np.isfinite(fa.depth).mean() > 0.3  # a textured scene, not an empty frame


def test_held_out_twins_draw_other_scenes_for_every_seed() -> None:
    # the only presets that share their base's streams
    variants = ("-close", "-tall", "-leafy", "-terraced", "-narrow", "-lanes")
    streams = [cfg.stream for name, cfg in PRESETS.items() if not name.endswith(variants)]
    assert len(streams) == len(set(streams))  # every other preset salts its own
    for train, held in TWINS.items():
        assert dataclasses.replace(get_preset(held), name=train, stream=0) == \
            dataclasses.replace(get_preset(train), stream=0)  # the same settings
        for seed in (0, 7):
            widths = [(drive_layout(seed, k, 20, train).lane_width, drive_layout(seed, k, 20, held).lane_width)
                      for k in range(8)]
            assert all(a != b for a, b in widths)
    a = make_sequence(3, 0, 2, 24, 64, preset="city", photos=False)
    b = make_sequence(3, 0, 2, 24, 64, preset="heldout-city", photos=False)
    assert a.scene.corners.shape != b.scene.corners.shape or not np.allclose(a.scene.corners, b.scene.corners)
    assert not np.allclose(a.scene.street.xz[400:800], b.scene.street.xz[400:800])


@pytest.mark.parametrize("preset", ["kitti-mix", "heldout-kitti-mix"])
def test_mix_shares_are_kittis(preset: str) -> None:
    n = 4000
    counts = Counter(drive_type(0, k, preset) for k in range(n))
    for name, share in MIX_SHARES:
        assert abs(counts[name] / n - share) < 0.03, (name, counts)
    other = [drive_type(0, k, "heldout-kitti-mix" if preset == "kitti-mix" else "kitti-mix") for k in range(200)]
    assert other != [drive_type(0, k, preset) for k in range(200)]
    assert drive_type(0, 5, "city") == "city"  # a preset without a mix: its own name


def test_a_mix_drive_is_drawn_as_its_type() -> None:
    seen = set()
    for k in range(40):
        kind, road = drive_type(1, k, "kitti-mix"), drive_layout(1, k, 20, "kitti-mix")
        seen.add(kind)
        cfg = drive_settings(1, k, "kitti-mix")
        assert cfg.stream == PRESETS["kitti-mix"].stream and cfg.name == "kitti-mix"
        if kind == "city":
            assert road.lanes >= 2 and not road.rural and not road.residential
        elif kind == "road":
            assert road.rural and road.lanes == 1
        elif kind == "residential":
            assert road.residential
        else:
            assert not road.residential and not road.rural
    assert seen == {name for name, _ in MIX_SHARES}


def test_unknown_preset_is_one_line() -> None:
    with pytest.raises(BadInputError, match="unknown preset 'town'; choose one of .*kitti-mix"):
        get_preset("town")


def _blank_scene(builder: _Builder):
    """A scene of the builder's prisms only (no street objects), from a small city drive's."""
    base = make_sequence(0, 0, 1, 24, 64, preset="city", photos=False).scene
    return dataclasses.replace(base, shadow=None, movers=None, **builder.arrays())


def _view(scene, width: int = 320, height: int = 96):
    from undemon.data.synth.rig import synth_camera
    cam = synth_camera(width, height)
    return render_view(scene, np.eye(4), cam)[1], cam


def test_a_van_at_a_known_distance_reads_that_depth_in_the_png(tmp_path: Path) -> None:
    seq = make_sequence(0, 0, 1, 24, 64, preset="city", photos=False)
    b = _Builder(seq.scene.street)
    rng = np.random.default_rng(0)
    length, _ = vehicles.van(b, rng, np.array([0.0, 0.0]), 0.0, 1.65)
    rows = b.rows
    b.rows = [(r[0] + np.array([0.0, 10.0 + length / 2]),) + tuple(r[1:]) for r in rows]  # its rear 10 m ahead
    hits, cam = _view(_blank_scene(b))
    centre = hits.depth[int(cam.cy), int(cam.cx)]
    assert abs(centre - 10.0) < 1e-6
    path = tmp_path / "d.png"
    path.write_bytes(encode_png16(np.where(np.isfinite(hits.depth), hits.depth, 0.0)))
    png = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert abs(png[int(cam.cy), int(cam.cx)] / 256.0 - 10.0) <= 1 / 256


@pytest.mark.parametrize("kind", vehicles.LARGE_KINDS)
def test_a_large_vehicle_beside_the_camera_fills_the_view_with_near_depth(kind: str) -> None:
    seq = make_sequence(0, 0, 1, 24, 64, preset="city", photos=False)
    b = _Builder(seq.scene.street)
    length, width = vehicles.large_vehicle(b, np.random.default_rng(1), np.array([0.0, 0.0]), 0.0, 1.65, kind)
    b.rows = [(r[0] + np.array([1.2 + width / 2, 1.0]),) + tuple(r[1:]) for r in b.rows]  # 1.2 m to the right
    hits, _ = _view(_blank_scene(b))
    near = hits.depth < 6.0
    assert near.mean() > 0.25 and near[:, hits.depth.shape[1] // 2 + 20:].mean() > 0.5
    assert 4.9 < length < 17.0 and 1.95 < width < 2.6


def test_pedestrians_cyclists_and_traffic_lights_show_in_the_ground_truth() -> None:
    seq = make_sequence(0, 0, 1, 24, 64, preset="city", photos=False)
    b = _Builder(seq.scene.street)
    rng = np.random.default_rng(2)
    people.pedestrian(b, rng, np.array([-1.0, 6.0]), 0.0, 1.65)
    people.cyclist(b, rng, np.array([1.5, 8.0]), 0.0, 1.65)
    from undemon.data.synth.city import traffic_light
    traffic_light(b, rng, np.array([3.0, 15.0]), 0.0, np.array([-1.0, 0.0]), 4.0, 1.65)
    hits, cam = _view(_blank_scene(b), 640, 192)
    person = hits.kind == PERSON
    assert person.sum() > 200 and (hits.kind == SIGNAL).sum() > 20 and (hits.kind == POLE).sum() > 20
    rows = np.nonzero(person[:, : int(cam.cx)].any(axis=1))[0]  # the pedestrian, left of the centre
    tall_px = rows.max() - rows.min() + 1
    assert 0.8 < tall_px * 6.0 / cam.fy / 1.55 < 1.35  # 1.55-1.95 m tall at 6 m (depth of its front ~5.9 m)
    depth = hits.depth[:, : int(cam.cx)][person[:, : int(cam.cx)]]
    assert 5.7 < np.median(depth) < 6.2


@pytest.fixture(scope="module")
def city_drive():
    return make_sequence(0, 0, 12, 48, 160, preset="city", photos=False)


def test_movers_move_keep_clear_of_the_camera_and_leave_the_rest_still(city_drive) -> None:
    seq, movers = city_drive, city_drive.scene.movers
    assert movers is not None and len(movers.track) >= 5
    s0, s1 = seq.scene.at_frame(0), seq.scene.at_frame(11)
    np.testing.assert_array_equal(s0.corners[:movers.start], s1.corners[:movers.start])
    moved = np.linalg.norm(s1.corners[movers.start:] - s0.corners[movers.start:], axis=-1).max(axis=1)
    assert (moved > 1.0).mean() > 0.3  # vehicles and cyclists move; some pedestrians stand
    for i in range(seq.frames):
        sc = seq.scene.at_frame(i)
        cam = seq.trajectory.poses[i][[0, 2], 3]
        d = footprint_distance(sc.corners[movers.start:], np.stack([cam, cam + 1e-3]), reach=5.0)
        assert d.min() > 1.0


def test_the_depth_png_is_the_moved_scene(tmp_path: Path, city_drive) -> None:
    generate(tmp_path, layout="raw", sequences=1, frames=3, height=48, width=160, seed=0, preset="city",
             photos=False)
    folder = next(tmp_path.glob("2000_01_01/*_sync"))
    seq, movers = city_drive, city_drive.scene.movers
    from undemon.data.synth.rig import synth_camera
    for i in (0, 2):
        png = cv2.imread(str(folder / "proj_depth" / "groundtruth" / "image_02" / f"{i:010d}.png"),
                         cv2.IMREAD_UNCHANGED)
        hits = render_view(seq.scene.at_frame(i), seq.trajectory.poses[i], synth_camera(160, 48))[1]
        ok = np.isfinite(hits.depth) & (hits.depth < 255)
        assert np.abs(png[ok] / 256.0 - hits.depth[ok]).max() <= 1 / 256 + 1e-6
        on_mover = hits.obj >= movers.start
        assert on_mover.any()
        # A hit on a mover lies on the prism's side face where that frame puts it.
        sc = seq.scene.at_frame(i)
        flat = np.flatnonzero(on_mover & (hits.face < 4))
        pts = hits.point(flat)[:, [0, 2]]
        obj = hits.obj.ravel()[flat]
        a, e = sc.corners[obj, hits.face.ravel()[flat]], np.roll(sc.corners, -1, axis=1)[obj, hits.face.ravel()[flat]]
        cross = (e - a)[:, 0] * (pts - a)[:, 1] - (e - a)[:, 1] * (pts - a)[:, 0]
        assert np.abs(cross / np.linalg.norm(e - a, axis=1)).max() < 1e-6


def test_moving_pixels_are_a_moderate_share() -> None:
    shares = []
    for preset in ("city", "traffic", "road"):
        for k in range(2):
            seq = make_sequence(0, k, 3, 24, 80, preset=preset, photos=False)
            if seq.scene.movers is None:
                shares.append(0.0)
                continue
            hits = render_view(seq.scene.at_frame(2), seq.trajectory.poses[2], seq.camera)[1]
            shares.append(float((hits.obj >= seq.scene.movers.start).mean()))
    assert 0.0 < np.mean(shares) < 0.2, shares


def test_the_lead_car_stays_5_to_40_m_ahead_and_never_reverses() -> None:
    times = np.arange(300) * 0.1
    cam_u = np.cumsum(np.where((times > 10) & (times < 15), 0.0, 1.2))  # a stop of 5 s
    u = lead_track(np.random.default_rng(4), cam_u, times, 4.8)
    rear = u - 2.4 - cam_u
    assert rear.min() >= 5.0 - 1e-9 and np.all(np.diff(u) >= 0)
    assert rear.max() < 60.0 and np.percentile(rear, 90) <= 40.0 + 1e-9
    np.testing.assert_array_equal(lead_track(np.random.default_rng(4), cam_u[:100], times[:100], 4.8), u[:100])


def test_the_exposure_opens_under_a_bridge_and_overshoots_after() -> None:
    times = np.arange(80) * 0.1
    cam_u = times * 10.0
    g = cover_gain(times, cam_u, ((20.0, 50.0, 1.8),))
    assert g[0] == 1.0 and g[15] == 1.0
    assert g[45] > 1.6 and np.all(np.diff(g[17:50]) > 0)
    assert 1.0 < g[60] < g[50] and g[79] < 1.05
    np.testing.assert_array_equal(cover_gain(times[:40], cam_u[:40], ((20.0, 50.0, 1.8),)), g[:40])


@pytest.mark.slow
def test_road_drives_have_rails_fences_bridges_and_far_fields() -> None:
    found = {"bridge": False, "rail": False, "far": False}
    for k in range(6):
        seq = make_sequence(0, k, 2, 48, 160, preset="road", photos=False)
        sc = seq.scene
        found["rail"] |= bool((sc.kind == RAIL).any())
        deck = (sc.kind == BRIDGE) & (sc.y_bottom < 1.65 - 3.5)
        if deck.any():
            found["bridge"] = True
            centre = sc.corners[deck].mean(axis=1)
            sun, sky = sc.shadow.lookup(*sc.uv.lookup(centre[:, 0], centre[:, 1]))
            assert np.median(sky) < 0.6  # the road under a deck sees little sky
        hits = render_view(sc, seq.trajectory.poses[0], seq.camera)[1]
        ground = np.isfinite(hits.depth) & (hits.kind == 0)
        found["far"] |= bool((hits.depth[ground] > 150).any())
        assert not (sc.kind == AWNING).any()
    assert all(found.values()), found
