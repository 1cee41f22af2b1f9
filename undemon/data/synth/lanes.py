"""One-lane residential lanes: a single lane between garages, board fences, hedges and houses
standing right at its edge (numpy).

A ``single_lanes`` preset draws a share (``LANE_SHARE``) of its residential streets as such a lane:
one lane of ``LANE_WIDTH_M`` with the camera on its centre (no lane changes, no painted lines), a
narrow sidewalk of ``LANE_SIDEWALK_M`` on each side, parking on the right at most, and along both
sides a frontage of pieces drawn one after another: rows of garages with their doors, tall board
fences with a house behind some of them, tall hedges with a tree behind, houses flush with the edge,
and short gaps (drives) between them.
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth import props
from undemon.data.synth.kinds import BOX, BUILDING, PHOTO, WALL
from undemon.data.synth.street_parts import _Builder, _facade_params

LANE_SHARE = 0.35                # of the residential streets of a ``single_lanes`` preset
LANE_WIDTH_M = (3.2, 4.4)        # the one lane, curb to curb without the parking lane
LANE_SIDEWALK_M = (0.6, 1.2)     # each side's sidewalk; the frontage starts at its outer edge
LANE_PARKING = 0.3               # the share of lanes with a parking lane on the right
GARAGE_WIDTH_M = (2.8, 3.4)
GARAGE_HEIGHT_M = (2.3, 3.0)
FENCE_HEIGHT_M = (1.6, 2.4)
#: (piece, probability) of each piece of a lane's frontage, drawn in turn along the street
PIECES = (("garages", 0.3), ("fence", 0.3), ("hedge", 0.15), ("house", 0.15), ("gap", 0.1))
_WOOD = np.array([[0.42, 0.30, 0.18], [0.55, 0.42, 0.28], [0.30, 0.24, 0.18], [0.62, 0.58, 0.50]])
_DOORS = np.array([[0.25, 0.25, 0.27], [0.70, 0.70, 0.68], [0.35, 0.25, 0.18], [0.30, 0.38, 0.45]])


def _plain(colour: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Box or wall material parameters of ``colour`` [3] without a photo."""
    return np.r_[np.clip(colour, 0.05, 0.95), rng.uniform(0, 1000), np.zeros(PHOTO - 4), -1.0, 2.0]


def _garages(b: _Builder, rng: np.random.Generator, side: float, edge: float, u: float, y_ground: float) -> float:
    """A row of 2-6 garages (flat roofed, 2.3-3 m high) flush with ``edge``, each with a door on the
    lane; returns the row's end u."""
    height, depth = rng.uniform(*GARAGE_HEIGHT_M), rng.uniform(5.5, 7.0)
    front = edge + rng.uniform(0.0, 0.3)
    params = _facade_params(rng, u)
    door = _plain(_DOORS[int(rng.integers(len(_DOORS)))] * rng.uniform(0.8, 1.2, 3), rng)
    for _ in range(int(rng.integers(2, 7))):
        width = rng.uniform(*GARAGE_WIDTH_M)
        b.quad_street(u, u + width, side * front, side * (front + depth), y_ground - height, y_ground, BUILDING,
                      params, front_is_u=True)
        door_w, door_h = width - rng.uniform(0.4, 0.7), rng.uniform(2.0, min(2.25, height - 0.1))
        b.box_at(u + width / 2, side * (front - 0.04), door_w, 0.08, y_ground - door_h, y_ground, WALL, door,
                 joined=True)
        u += width
    return u


def _fence(b: _Builder, rng: np.random.Generator, side: float, edge: float, u: float, y_ground: float) -> float:
    """A board fence 1.6-2.4 m high along ``edge`` (pieces of at most 3 m), with a house 2-8 m behind
    it on 60% of them; returns its end u."""
    length, height, thick = rng.uniform(4.0, 20.0), rng.uniform(*FENCE_HEIGHT_M), rng.uniform(0.05, 0.1)
    params = _plain(_WOOD[int(rng.integers(len(_WOOD)))] * rng.uniform(0.75, 1.2, 3), rng)
    edges = np.linspace(u, u + length, max(1, int(np.ceil(length / 3.0))) + 1)
    for j, (a, c) in enumerate(zip(edges[:-1], edges[1:])):
        b.quad_street(a, c, side * edge, side * (edge + thick), y_ground - height, y_ground, BOX, params,
                      joined=j > 0)
    if rng.random() < 0.6:
        _house(b, rng, side, edge + rng.uniform(2.0, 8.0), u + rng.uniform(0.0, 3.0), y_ground, (6.0, 11.0))
    return u + length


def _house(b: _Builder, rng: np.random.Generator, side: float, front: float, u: float, y_ground: float,
           heights: tuple[float, float] = (6.0, 12.0)) -> float:
    """A house 8-14 m long with its facade at ``front`` (metres from the centre line); returns its end u."""
    length, height, depth = rng.uniform(8.0, 14.0), rng.uniform(*heights), rng.uniform(8.0, 12.0)
    b.quad_street(u, u + length, side * front, side * (front + depth), y_ground - height, y_ground, BUILDING,
                  _facade_params(rng, u), front_is_u=True)
    return u + length


def _hedge(b: _Builder, rng: np.random.Generator, side: float, edge: float, u: float, y_ground: float,
           leaf: int) -> float:
    """A tall hedge at ``edge`` with a big tree 1.5-3 m behind it; returns its end u."""
    length = rng.uniform(4.0, 15.0)
    props.hedge(b, rng, u, u + length, side * (edge + 0.5), y_ground, leaf, tall=True)
    props.tree(b, rng, b.street.to_world(u + length * rng.uniform(0.2, 0.8), side * (edge + rng.uniform(1.5, 3.0))),
               y_ground, big=True, leaf_photo=leaf)
    return u + length


def lane_frontage(b: _Builder, rng: np.random.Generator, side: float, edge: float, u_lo: float, u_hi: float,
                  y_ground: float, leaf: int = -1) -> None:
    """One side of a lane from ``u_lo`` to ``u_hi`` (street metres): ``PIECES`` drawn in turn, the
    frontage at ``edge`` (metres from the centre line: the curb plus the sidewalk); ``side`` +1 right,
    -1 left; ``leaf``: the street's leafy photo (-1 none)."""
    kinds, weights = zip(*PIECES)
    u = u_lo + rng.uniform(0.0, 3.0)
    while u < u_hi:
        piece = kinds[int(rng.choice(len(kinds), p=np.array(weights) / sum(weights)))]
        if piece == "garages":
            u = _garages(b, rng, side, edge, u, y_ground)
        elif piece == "fence":
            u = _fence(b, rng, side, edge, u, y_ground)
        elif piece == "hedge":
            u = _hedge(b, rng, side, edge, u, y_ground, leaf)
        elif piece == "house":
            u = _house(b, rng, side, edge + rng.uniform(0.0, 0.3), u, y_ground)
        else:
            u += rng.uniform(1.0, 4.0)
        u += rng.uniform(0.0, 0.5)
