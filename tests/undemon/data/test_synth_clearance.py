"""The camera never drives into a solid: clearance of every camera centre from every prism.

Objects are placed in street coordinates; where a street curves back on itself (a loop, the
inside of a sharp bend) objects of one stretch land on the road of another. Before the fix
these 40-frame drives (seed/index) passed through such objects: train 0/8, 1/7, 1/9;
heldout-wide 0/2, 0/4, 1/6, 1/8.
"""

from __future__ import annotations

import numpy as np
import pytest

from undemon.data.synth.scene import CABIN, CAR, CLEARANCE_M, CROWN, TRUNK, footprint_distance
from undemon.data.synth.sequence import make_sequence

MIN_CLEARANCE_M = 1.0


def _clearance(corners: np.ndarray, y_top: np.ndarray, y_bottom: np.ndarray, cams: np.ndarray) -> np.ndarray:
    """[F, N] 3D distance (metres, 0 inside) from camera centres ``cams`` [F, 3] to the prisms
    (convex footprints ``corners`` [N, 4, 2] in (x, z), world y from ``y_top`` to ``y_bottom``)."""
    a, b = corners[None], np.roll(corners, -1, axis=1)[None]
    p = cams[:, None, None, [0, 2]]
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-12), 0.0, 1.0)
    to_edges = np.linalg.norm(p - (a + t[..., None] * ab), axis=-1).min(-1)
    # Inside a convex footprint: on the same side of every (non-degenerate) edge as its centre.
    centre = corners.mean(axis=1)[None, :, None]
    cross = lambda q: ab[..., 0] * (q[..., 1] - a[..., 1]) - ab[..., 1] * (q[..., 0] - a[..., 0])  # noqa: E731
    inside = np.all(cross(p) * cross(centre) > 0, axis=-1)
    horizontal = np.where(inside, 0.0, to_edges)
    y = cams[:, None, 1]
    vertical = np.maximum(0.0, np.maximum(y_top[None] - y, y - y_bottom[None]))
    return np.hypot(horizontal, vertical)


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["train", "heldout-wide"])
def test_camera_centres_keep_clear_of_every_object(preset: str) -> None:
    worst = []
    for seed in (0, 1):
        for index in range(10):
            seq = make_sequence(seed, index, 40, 16, 32, preset=preset, photos=False)
            sc = seq.scene
            d = _clearance(sc.corners, sc.y_top, sc.y_bottom, seq.trajectory.poses[:, :3, 3])
            frame, obj = np.unravel_index(np.argmin(d), d.shape)
            worst.append((float(d[frame, obj]), seed, index, int(frame), int(sc.kind[obj])))
    too_close = [w for w in worst if w[0] < MIN_CLEARANCE_M]
    assert not too_close, f"(clearance m, seed, drive, frame, kind) closer than {MIN_CLEARANCE_M} m: {too_close}"
    assert CLEARANCE_M >= MIN_CLEARANCE_M


@pytest.mark.parametrize("preset, seed, index, frames", [("train", 0, 8, 14), ("heldout-wide", 1, 6, 8)])
def test_rendered_depth_is_never_inside_an_object(preset: str, seed: int, index: int, frames: int) -> None:
    """Frames that were one textured surface at ~0.05 m depth (the camera inside a prism)."""
    seq = make_sequence(seed, index, frames, 24, 48, preset=preset, photos=False)
    medians = [float(np.median(seq.render(i).depth)) for i in range(frames)]
    assert min(medians) > 1.0, medians


def test_dropped_objects_go_whole_and_the_rest_stay() -> None:
    """A cabin is never left without its car body nor a crown without its trunk; objects beside
    the road (parked cars at >= 1.2 m from the path) stay."""
    for seed, index in ((0, 8), (1, 9)):
        sc = make_sequence(seed, index, 40, 16, 32, photos=False).scene
        centres = sc.corners.mean(axis=1)
        for top, base in ((CABIN, CAR), (CROWN, TRUNK)):
            for c in centres[sc.kind == top]:
                assert np.min(np.linalg.norm(centres[sc.kind == base] - c, axis=1)) < 1.0
        assert np.sum(sc.kind == CAR) >= 5


def test_footprint_distance() -> None:
    square = np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]])
    far = square + 20.0
    path = np.stack([np.full(11, -2.0), np.linspace(-5.0, 5.0, 11)], axis=1)  # x = -2, along z
    np.testing.assert_allclose(footprint_distance(np.concatenate([square, far]), path), [2.0, np.inf])
    np.testing.assert_allclose(footprint_distance(square, path, reach=100.0), [2.0])
    diagonal = np.array([[-3.0, 4.0], [4.0, -3.0]])   # crosses the square between vertices
    np.testing.assert_allclose(footprint_distance(square, diagonal), [0.0])
    inside = np.array([[0.4, 0.5], [0.6, 0.5]])       # wholly inside
    np.testing.assert_allclose(footprint_distance(square, inside), [0.0])
    corner = np.array([[3.0, -1.0], [-1.0, 3.0]])     # touches the corner (1, 1)
    np.testing.assert_allclose(footprint_distance(square, corner), [0.0])
    corner = np.array([[4.0, 0.0], [0.0, 4.0]])
    np.testing.assert_allclose(footprint_distance(square, corner), [np.sqrt(2.0)])


def test_no_footprint_collapses_on_the_inside_of_a_tight_curve() -> None:
    """heldout-wide drive 1 of seed 0 curves tighter than its setbacks: footprints folded to a
    segment there were traced as half-planes, a wall 5 cm in front of the camera on ~30% of the
    image in frames 40-46 and 129-141."""
    from undemon.data.synth.render import render_view

    seq = make_sequence(seed=0, index=1, frames=150, height=32, width=64, preset="heldout-wide", photos=False)
    c = seq.scene.corners
    area = 0.5 * np.abs(np.sum(c[:, :, 0] * np.roll(c[:, :, 1], -1, 1) - np.roll(c[:, :, 0], -1, 1) * c[:, :, 1],
                               axis=1))
    edges = np.linalg.norm(np.roll(c, -1, axis=1) - c, axis=2)
    assert (area / edges.max(axis=1)).min() >= 0.01  # at least 1 cm wide (sign posts are 5-8 cm, plates 3 cm)
    e = np.roll(c, -1, axis=1) - c
    turn = e[..., 0] * np.roll(e, -1, axis=1)[..., 1] - e[..., 1] * np.roll(e, -1, axis=1)[..., 0]
    assert np.all((turn > 0).all(axis=1) | (turn < 0).all(axis=1))  # convex, not folded
    for i in (43, 135):
        _, hits, _ = render_view(seq.scene, seq.trajectory.poses[i], seq.camera)
        assert hits.depth.min() > 1.0, (i, hits.depth.min())
