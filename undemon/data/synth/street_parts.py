"""The pieces every street type builds with: the road layout, the prism builder (footprints,
materials, the clearance from the camera's path), facades, street lights and sign posts, trees.

``undemon.data.synth.scene`` builds residential and town streets with them, ``city`` and
``rural`` the other street types; none of those modules imports another's street type.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from undemon.data.synth import bridges, props
from undemon.data.synth.kinds import (
    BRIDGE,
    N_PARAMS,
    PHOTO,
)
from undemon.data.synth.path import StreetPath
from undemon.data.synth.rig import CAMERA_HEIGHT_M

__all__ = ["RoadLayout", "footprint_distance"]

_FACADE_COLOURS = np.array([[0.78, 0.70, 0.58], [0.62, 0.34, 0.26], [0.55, 0.55, 0.53], [0.85, 0.83, 0.78],
                            [0.50, 0.56, 0.62], [0.72, 0.56, 0.40], [0.66, 0.62, 0.50], [0.45, 0.40, 0.38]])


@dataclass(frozen=True)
class RoadLayout:
    """Lateral layout in street coordinates (metres, v > 0 right): curbs, lines, crossings."""

    curb_left: float
    curb_right: float
    centre_line: float | None = -1.75  # None: no centre line (a one-lane lane)
    edge_lines: tuple[float, ...] = ()
    crossings: tuple[float, ...] = ()  # u of the start of each 4 m zebra crossing
    lane_width: float = 3.5
    lanes: int = 1                     # lanes a direction
    lane_lines: tuple[float, ...] = ()  # dashed lines between lanes of one direction
    photo_road: int = -1               # photographic texture index modulating the asphalt (-1 = none)
    photo_side: int = -1               # ... and the sidewalks
    residential: bool = False          # a narrow street of houses, front gardens, hedges and trees
    close_frontage: bool = False       # residential, with the houses and garden trees close to the sidewalk
    narrow: tuple[bool, bool] = (False, False)  # (right, left) residential sides: no parking, a narrow sidewalk
    single_lane: bool = False          # residential: one lane between garages, fences and hedges (``lanes``)
    asphalt: tuple[float, float, float] = (0.30, 0.30, 0.31)  # mean albedo of the road surface
    rural: bool = False                # a country road: grass verge and fields beyond the shoulders


def _normals(corners: np.ndarray) -> np.ndarray:
    edges = np.roll(corners, -1, axis=1) - corners
    n = np.stack([edges[..., 1], -edges[..., 0]], axis=-1)
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    mid = corners + 0.5 * edges
    centre = corners.mean(axis=1, keepdims=True)
    flip = np.sum(n * (mid - centre), axis=-1, keepdims=True) < 0
    return np.where(flip, -n, n)


class _Builder:
    def __init__(self, street: StreetPath) -> None:
        self.street = street
        self.rows: list[tuple] = []
        self.groups: list[int] = []  # object of each row: a car body and its cabin, a trunk and its crown share one

    def quad_street(self, u0: float, u1: float, v0: float, v1: float, y_top: float, y_bottom: float, kind: int,
                    params: np.ndarray, front_is_u: bool = False, joined: bool = False) -> None:
        """Footprint with corners at street coordinates (u0,v0) (u1,v0) (u1,v1) (u0,v1).

        With ``front_is_u`` the texture coordinate along the first edge is the street's u.
        """
        pts = self.street.to_world(np.array([u0, u1, u1, u0]), np.array([v0, v0, v1, v1]))
        self._add(pts, y_top, y_bottom, kind, params, (u0, u1) if front_is_u else None, joined)

    def box_at(self, uc: float, vc: float, length: float, width: float, y_top: float, y_bottom: float, kind: int,
               params: np.ndarray, yaw_offset: float = 0.0, joined: bool = False) -> None:
        """Rectangle of ``length`` along the street and ``width`` across, centred at (uc, vc).

        ``joined``: part of the same object as the previous row (kept or dropped with it).
        """
        c = self.street.to_world(uc, vc)
        h = float(self.street.at(uc)[1]) + yaw_offset
        self.box_world(c, h, length, width, y_top, y_bottom, kind, params, joined)

    def box_world(self, centre: np.ndarray, heading: float, length: float, width: float, y_top: float,
                  y_bottom: float, kind: int, params: np.ndarray, joined: bool = False) -> None:
        """Rectangle of ``length`` along ``heading`` and ``width`` across, centred at world (x, z) ``centre``."""
        c = np.asarray(centre, np.float64)
        f, r = np.array([np.sin(heading), np.cos(heading)]), np.array([np.cos(heading), -np.sin(heading)])
        pts = np.stack([c - f * length / 2 - r * width / 2, c + f * length / 2 - r * width / 2,
                        c + f * length / 2 + r * width / 2, c - f * length / 2 + r * width / 2])
        self._add(pts, y_top, y_bottom, kind, params, None, joined)

    def _add(self, pts: np.ndarray, y_top: float, y_bottom: float, kind: int, params: np.ndarray,
             front: tuple[float, float] | None, joined: bool = False) -> None:
        lengths = np.linalg.norm(np.roll(pts, -1, axis=0) - pts, axis=1)
        starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        alen = lengths.copy()
        if front is not None:
            starts[0], alen[0] = front[0], front[1] - front[0]
        self.rows.append((pts, y_top, y_bottom, kind, starts, alen, np.asarray(params, np.float32)))
        self.groups.append(self.groups[-1] if joined and self.groups else len(self.groups))

    def drop_near(self, path_xz: np.ndarray, clearance: float) -> None:
        """Drop every object (all rows of its group) whose footprint comes within ``clearance``
        metres of the polyline ``path_xz`` [M, 2] (world x, z)."""
        if not self.rows or len(path_xz) < 2:
            return
        near = footprint_distance(np.stack([r[0] for r in self.rows]), path_xz, reach=clearance) < clearance
        overhead = np.array([r[3] == BRIDGE and r[2] < CAMERA_HEIGHT_M - bridges.OVERHEAD_M for r in self.rows])
        self._drop_groups(near & ~overhead)  # a bridge's deck passes over the camera

    def drop_degenerate(self, min_width_m: float = 0.01) -> None:
        """Drop every object (all rows of its group) with a footprint that is not strictly convex
        or thinner than ``min_width_m`` (area over its longest edge).

        On the inner side of a curve tighter than an object's distance from the centre line, the
        street's offset curve folds onto itself and a footprint collapses to a segment or folds
        into a bow-tie; the tracer would take such a prism for a half-plane (its two edge normals
        point the same way) and draw a wall right in front of the camera. Thin posts (5 cm
        across) and sign plates (3 cm) stay.
        """
        if not self.rows:
            return
        bad = ~_proper_footprints(np.stack([r[0] for r in self.rows]), min_width_m)
        self._drop_groups(bad)

    def _drop_groups(self, rows: np.ndarray) -> None:
        """Drop the objects (every row of their groups) that own any of the rows flagged in ``rows`` [N] bool."""
        drop = set(np.asarray(self.groups)[rows].tolist())
        keep = [i for i, g in enumerate(self.groups) if g not in drop]
        self.rows = [self.rows[i] for i in keep]
        self.groups = [self.groups[i] for i in keep]

    def arrays(self) -> dict[str, np.ndarray]:
        self.drop_degenerate()
        if not self.rows:
            raise ValueError("empty scene")
        corners = np.stack([r[0] for r in self.rows])
        return dict(corners=corners, normals=_normals(corners),
                    y_top=np.array([r[1] for r in self.rows]), y_bottom=np.array([r[2] for r in self.rows]),
                    kind=np.array([r[3] for r in self.rows], dtype=np.int16),
                    edge_a0=np.stack([r[4] for r in self.rows]), edge_alen=np.stack([r[5] for r in self.rows]),
                    params=np.stack([_full_params(r[6]) for r in self.rows]))


def _proper_footprints(corners: np.ndarray, min_width_m: float = 0.01) -> np.ndarray:
    """[N] True where the quadrilaterals ``corners`` [N, 4, 2] turn the same way at every corner
    (sine of the turn above 1e-3) and are at least ``min_width_m`` wide (area / longest edge)."""
    e = np.roll(corners, -1, axis=1) - corners
    en = np.roll(e, -1, axis=1)
    lens = np.linalg.norm(e, axis=2)
    sin = (e[..., 0] * en[..., 1] - e[..., 1] * en[..., 0]) / np.maximum(lens * np.roll(lens, -1, axis=1), 1e-12)
    convex = np.all(sin > 1e-3, axis=1) | np.all(sin < -1e-3, axis=1)
    c = corners
    area = 0.5 * np.abs(np.sum(c[:, :, 0] * np.roll(c[:, :, 1], -1, 1) - np.roll(c[:, :, 0], -1, 1) * c[:, :, 1],
                               axis=1))
    return convex & (area / np.maximum(lens.max(axis=1), 1e-12) >= min_width_m)


def _full_params(p: np.ndarray) -> np.ndarray:
    """A material row padded to N_PARAMS; a short row (no photo slot) gets photo index -1."""
    if p.size <= PHOTO:
        p = np.r_[p, np.zeros(PHOTO - p.size), -1.0]
    return np.pad(p, (0, N_PARAMS - p.size)).astype(np.float32)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` [..., 2] to segments a -> b (``a``, ``b`` broadcast with ``p``)."""
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def footprint_distance(corners: np.ndarray, path_xz: np.ndarray, reach: float = 10.0) -> np.ndarray:
    """[N] least distance (metres, 0 where they touch) between the convex footprints ``corners``
    [N, 4, 2] and the polyline ``path_xz`` [M, 2] in the ground plane (x, z); exact below
    ``reach``, inf for footprints farther than that."""
    out = np.full(len(corners), np.inf)
    seg_a, seg_b = path_xz[:-1], path_xz[1:]
    centre = corners.mean(axis=1)
    radius = np.linalg.norm(corners - centre[:, None], axis=-1).max(axis=1)
    step = float(np.linalg.norm(seg_b - seg_a, axis=1).max())
    edge_b = np.roll(corners, -1, axis=1)
    normals = _normals(corners)
    for n in range(len(corners)):
        # A segment within ``reach`` of the footprint has its start within this of the centre.
        s = np.nonzero(np.linalg.norm(seg_a - centre[n], axis=1) < radius[n] + step + reach)[0]
        if not s.size:
            continue
        pts = np.concatenate([seg_a[s], seg_b[s]])
        d_corner = _segment_distance(corners[n][:, None], seg_a[s][None], seg_b[s][None]).min()
        d_vertex = _segment_distance(pts[:, None], corners[n][None], edge_b[n][None]).min()
        inside = np.all(np.einsum("ked,ed->ke", pts[:, None] - corners[n][None], normals[n]) < 0, axis=1).any()
        crossing = _crosses(seg_a[s], seg_b[s], corners[n], edge_b[n])
        d = 0.0 if inside or crossing else min(d_corner, d_vertex)
        out[n] = d if d < reach else np.inf
    return out


def _crosses(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> bool:
    """Whether any segment a -> b [K, 2] properly crosses any edge c -> d [E, 2]."""
    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
    a, b, c, d = a[:, None], b[:, None], c[None], d[None]
    return bool(np.any((orient(a, b, c) * orient(a, b, d) < 0) & (orient(c, d, a) * orient(c, d, b) < 0)))


def _pick_named(rng: np.random.Generator, names: tuple[str, ...], wanted: tuple[str, ...], probability: float) -> int:
    """Index in ``names`` of one of the ``wanted`` photos, or -1 (same random numbers either way)."""
    r, i = rng.random(), int(rng.integers(1 << 30))
    options = [j for j, n in enumerate(names) if n in wanted]
    return options[i % len(options)] if options and r < probability else -1


def _facade_params(rng: np.random.Generator, start_u: float, photo: int = -1) -> np.ndarray:
    base = _FACADE_COLOURS[rng.integers(len(_FACADE_COLOURS))] * rng.uniform(0.85, 1.1, 3)
    return np.array([*np.clip(base, 0.05, 0.95),
                     rng.uniform(2.9, 3.6),      # 3 floor height
                     rng.uniform(1.6, 3.2),      # 4 window spacing along the facade
                     rng.uniform(0.45, 0.7),     # 5 window width as a fraction of spacing
                     rng.uniform(0.4, 0.6),      # 6 window height as a fraction of the floor
                     float(rng.random() < 0.35),  # 7 bricks
                     start_u,                    # 8 pattern origin along the street
                     rng.uniform(3.5, 4.5),      # 9 ground floor height
                     rng.uniform(0, 1000),       # 10 texture offset (noise differs between buildings)
                     rng.uniform(0.0, 1.0),      # 11 window tint
                     photo,                      # 12 photographic texture (-1 = none)
                     rng.uniform(1.0, 4.5),      # 13 metres the photo spans (its scale)
                     rng.uniform(0.0, 40.0),     # 14 vertical crop offset, metres
                     float(rng.random() < 0.85)])  # 15 photo as luminance detail (1) or tinted colour (0)


def _poles(b: _Builder, rng: np.random.Generator, side: float, curb: float, u_lo: float, u_hi: float,
           y_ground: float) -> None:
    """Street lights (a pole, an arm over the road, a lamp) and thin sign posts near the curb."""
    u = u_lo + rng.uniform(0.0, 10.0)
    while u < u_hi:
        heading = float(b.street.at(u)[1])
        if rng.random() < 0.55:
            centre = b.street.to_world(u, side * (abs(curb) + 0.5))
            inward = b.street.to_world(u, side * (abs(curb) - 0.5)) - centre
            props.street_light(b, rng, centre, heading, inward / max(float(np.linalg.norm(inward)), 1e-9), y_ground)
        else:
            props.sign_post(b, rng, b.street.to_world(u, side * (abs(curb) + 0.35)), heading, y_ground)
        u += rng.uniform(10.0, 30.0)


def _trees(b: _Builder, rng: np.random.Generator, side: float, curb: float, u_lo: float, u_hi: float,
           y_ground: float, dense: bool = False, leaf: int = -1) -> None:
    """Street trees on the sidewalk (every 7-25 m)."""
    u = u_lo + rng.uniform(0.0, 15.0)
    while u < u_hi:
        if rng.random() < (0.75 if dense else 0.5):
            props.tree(b, rng, b.street.to_world(u, side * (abs(curb) + rng.uniform(0.9, 1.4))), y_ground,
                       leaf_photo=leaf)
        u += rng.uniform(7.0, 15.0) if dense else rng.uniform(10.0, 25.0)
