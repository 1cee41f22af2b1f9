"""Roads through fields and woods (the ``road`` presets).

One lane a direction (3.0-3.6 m) with edge lines and a 0.3-1.0 m shoulder, then a grass verge
and fields to the horizon (``RoadLayout.rural``: the ground beyond the shoulder is shaded as
verge and farmland). Each side is a run of stretches of 40-200 m: open fields (a fence 3-8 m out
on half of them: posts and two rails; a distant tree line 40-150 m away, sometimes a farm
house 30-80 m away), woods (big trees every 3-6 m in two staggered rows 3-9 m out, in front of
a 10-18 m wall of foliage), or a tree line 2-5 m out. Guard rails (kind ``RAIL``: a steel beam
0.45-0.78 m above the road on posts every 2-4 m) line a third of the stretches; wooden utility
poles (8-10 m) stand every 40-60 m on one side.
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth import props
from undemon.data.synth.kinds import BUILDING, CROWN, PHOTO, POLE, RAIL, ROOF
from undemon.data.synth.presets import SynthSettings
from undemon.data.synth.street_parts import RoadLayout, _facade_params

__all__ = ["rural_layout", "build_road", "guard_rail", "fence"]

_WOOD = np.array([0.35, 0.25, 0.16])


def rural_layout(rng: np.random.Generator, cfg: SynthSettings, u_hi: float) -> tuple[RoadLayout, bool, bool, float,
                                                                                       float]:
    """(layout, no parking, no parking, verge right, verge left) of a country road, metres."""
    lane_w = float(rng.uniform(*cfg.lane_width))
    shoulder_r, shoulder_l = rng.uniform(0.3, 1.0), rng.uniform(0.3, 1.0)
    road = RoadLayout(curb_left=-1.5 * lane_w - shoulder_l, curb_right=lane_w / 2 + shoulder_r,
                      centre_line=-0.5 * lane_w, edge_lines=(-1.5 * lane_w, lane_w / 2), lane_width=lane_w, lanes=1,
                      rural=True)
    return road, False, False, float(rng.uniform(*cfg.sidewalk)), float(rng.uniform(*cfg.sidewalk))


def _pieces(u0: float, u1: float, step: float) -> np.ndarray:
    return np.linspace(u0, u1, max(1, int(np.ceil((u1 - u0) / step))) + 1)


def guard_rail(b, rng: np.random.Generator, u0: float, u1: float, v: float, y_ground: float) -> None:
    """A steel guard rail from street ``u0`` to ``u1`` at lateral ``v``: posts and a beam in <= 4 m pieces."""
    steel = np.array([0.62, 0.63, 0.65]) * rng.uniform(0.8, 1.1)
    params = np.array([*steel, rng.uniform(0, 1000)])
    posts = _pieces(u0, u1, rng.uniform(2.0, 4.0))
    for u in posts:
        b.box_at(u, v + np.sign(v) * 0.12, 0.12, 0.12, y_ground - 0.75, y_ground, POLE, params * [0.7, 0.7, 0.7, 1])
    for a, c in zip(posts[:-1], posts[1:]):
        b.quad_street(a, c, v - 0.05, v + 0.05, y_ground - 0.78, y_ground - 0.45, RAIL, params, front_is_u=True)


def fence(b, rng: np.random.Generator, u0: float, u1: float, v: float, y_ground: float) -> None:
    """A wooden fence: posts every 2.5-3.5 m and two rails between them."""
    params = np.array([*_WOOD * rng.uniform(0.7, 1.4), rng.uniform(0, 1000)])
    posts = _pieces(u0, u1, rng.uniform(2.5, 3.5))
    height = rng.uniform(1.0, 1.4)
    for u in posts:
        b.box_at(u, v, 0.12, 0.12, y_ground - height, y_ground, POLE, params)
    for a, c in zip(posts[:-1], posts[1:]):
        for y in (0.45, height - 0.15):
            b.quad_street(a, c, v - 0.03, v + 0.03, y_ground - y - 0.1, y_ground - y, POLE, params)


def _foliage(rng: np.random.Generator, leaf: int) -> np.ndarray:
    tint = np.array([0.16, 0.28, 0.10]) * rng.uniform(0.6, 1.2, 3)
    return np.r_[np.clip(tint, 0.03, 0.8), rng.uniform(0, 1000), np.zeros(PHOTO - 4), leaf, rng.uniform(1.5, 3.0),
                 rng.uniform(0, 50), 1.0]


def _woods(b, rng: np.random.Generator, side: float, edge: float, u0: float, u1: float, y_ground: float,
           leaf: int) -> None:
    """Big trees in two staggered rows from ``edge`` (|v|, metres) out, before a wall of foliage."""
    out = edge + rng.uniform(3.0, 9.0)
    u = u0 + rng.uniform(0.0, 3.0)
    while u < u1:
        for row in (0.0, 3.0):
            props.tree(b, rng, b.street.to_world(u + row / 2, side * (out + row + rng.uniform(0, 1.0))), y_ground,
                       big=True, leaf_photo=leaf)
        u += rng.uniform(3.0, 6.0)
    height, params = rng.uniform(10.0, 18.0), _foliage(rng, leaf)
    for a, c in zip(_pieces(u0, u1, 4.0)[:-1], _pieces(u0, u1, 4.0)[1:]):
        b.quad_street(a, c, side * (out + 6.0), side * (out + 9.0), y_ground - height * rng.uniform(0.9, 1.1),
                      y_ground, CROWN, params, front_is_u=True)


def _tree_row(b, rng: np.random.Generator, side: float, out: float, u0: float, u1: float, y_ground: float,
              leaf: int, gap: tuple[float, float]) -> None:
    u = u0 + rng.uniform(0.0, gap[0])
    while u < u1:
        props.tree(b, rng, b.street.to_world(u, side * (out + rng.uniform(-0.5, 0.5))), y_ground, big=True,
                   leaf_photo=leaf)
        u += rng.uniform(*gap)


def _farm(b, rng: np.random.Generator, side: float, u: float, edge: float, y_ground: float) -> None:
    """A farm house with a roof 30-80 m from the road."""
    out, length, depth, height = edge + rng.uniform(30.0, 80.0), rng.uniform(10.0, 20.0), rng.uniform(8.0, 12.0), \
        rng.uniform(5.0, 8.0)
    b.quad_street(u, u + length, side * out, side * (out + depth), y_ground - height, y_ground, BUILDING,
                  _facade_params(rng, u), front_is_u=True)
    b.quad_street(u + 1.0, u + length - 1.0, side * (out + 2.0), side * (out + depth - 2.0), y_ground - height - 3.0,
                  y_ground - height + 0.01, ROOF, np.array([0.45, 0.2, 0.12, rng.uniform(0, 1000)]), joined=True)


def _stretch(b, rng: np.random.Generator, side: float, edge: float, u0: float, u1: float, y_ground: float,
             leaf: int) -> None:
    """One stretch of the roadside: field, woods or a tree line (see the module docstring)."""
    what = rng.choice(["field", "woods", "trees"], p=[0.45, 0.3, 0.25])
    if rng.random() < 0.35:
        guard_rail(b, rng, u0, u1, side * (edge + 0.4), y_ground)
    if what == "woods":
        _woods(b, rng, side, edge, u0, u1, y_ground, leaf)
    elif what == "trees":
        _tree_row(b, rng, side, edge + rng.uniform(2.0, 5.0), u0, u1, y_ground, leaf, (6.0, 12.0))
    else:
        if rng.random() < 0.5:
            fence(b, rng, u0, u1, side * (edge + rng.uniform(3.0, 8.0)), y_ground)
        if rng.random() < 0.5:
            _tree_row(b, rng, side, edge + rng.uniform(40.0, 150.0), u0, u1, y_ground, leaf, (8.0, 20.0))
        if rng.random() < 0.3:
            _farm(b, rng, side, u0 + rng.uniform(0.0, 20.0), edge, y_ground)


def _utility_poles(b, rng: np.random.Generator, side: float, edge: float, u_lo: float, u_hi: float,
                   y_ground: float) -> None:
    u = u_lo + rng.uniform(0.0, 40.0)
    while u < u_hi:
        height = rng.uniform(8.0, 10.0)
        params = np.array([*_WOOD * rng.uniform(0.7, 1.2), rng.uniform(0, 1000)])
        b.box_at(u, side * (edge + 1.5), 0.26, 0.26, y_ground - height, y_ground, POLE, params)
        b.box_at(u, side * (edge + 1.5), 0.12, 1.8, y_ground - height + 0.6, y_ground - height + 0.75, POLE, params,
                 joined=True)
        if rng.random() < 0.2:
            props.sign_post(b, rng, b.street.to_world(u + 8.0, side * (edge + 0.6)), float(b.street.at(u)[1]),
                            y_ground)
        u += rng.uniform(40.0, 60.0)


def build_road(b, streams: list[np.random.Generator], road: RoadLayout, u_lo: float, u_hi: float, y_ground: float,
               leaf: int) -> None:
    """The static objects beside a country road (each side from its own streams)."""
    for j, (side, curb) in enumerate(((1.0, road.curb_right), (-1.0, road.curb_left))):
        rng = streams[5 * j]
        u = u_lo
        while u < u_hi:
            length = rng.uniform(40.0, 200.0)
            _stretch(b, rng, side, abs(curb), u, min(u + length, u_hi), y_ground, leaf)
            u += length
    pole_side = 1.0 if streams[10].random() < 0.5 else -1.0
    _utility_poles(b, streams[10], pole_side, abs(road.curb_right if pole_side > 0 else road.curb_left), u_lo, u_hi,
                   y_ground)
