"""Street objects built from vertical prisms: cars, trees, hedges, street lights, sign posts.

Each function adds the prisms of one object to a scene builder (``street_parts._Builder``: its
``box_world(centre_xz, heading, length, width, y_top, y_bottom, kind, params, joined)``), all
but the first part ``joined`` to it, so the clearance rule keeps or drops the object whole.
World y is down; ``y_ground`` is the road plane. Sizes are metres.

- A car: a body raised on two axle blocks (wheels, 0.6-0.7 m) up to the bonnet, a shoulder
  behind the bonnet up to the belt line, a two-step cabin (glass house and roof, shorter and
  narrower, so the windscreen and rear window slope in steps). Cars are
  4.2-4.8 m long, 1.7-1.9 m wide and 1.4-1.6 m high; one in ten is a van or SUV (to 5.1 x 2.0 x
  2.0 m). Material slots: 0-2 paint, 3 noise offset, 4 wheel inset from the ends, 5 wheel
  diameter, 6 facing (+1: the nose at the footprint's +heading end), 7 body bottom above the road
  (-1: a trim block, the shoulder between the bonnet and the belt line).
- A tree: a trunk and a crown of four stacked, turned blocks (an irregular, roundish outline).
- A hedge: a low leafy block along the street.
- A street light: a pole, an arm over the road and a lamp head; a sign post: a thin post with
  a sign plate facing along the street.
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth.kinds import CABIN, CAR, CROWN, HEDGE, PHOTO, POLE, SIGN, TRUNK, WHEEL

__all__ = ["car", "tree", "hedge", "street_light", "sign_post", "CAR_COLOURS", "HEDGE_HEIGHT_M", "TALL_HEDGE_HEIGHT_M"]

CAR_COLOURS = np.array([[0.75, 0.75, 0.76], [0.10, 0.10, 0.11], [0.55, 0.05, 0.05], [0.12, 0.20, 0.45],
                        [0.90, 0.90, 0.88], [0.35, 0.36, 0.38], [0.20, 0.35, 0.22], [0.70, 0.55, 0.15],
                        [0.60, 0.61, 0.63], [0.05, 0.06, 0.08], [0.80, 0.80, 0.80], [0.40, 0.10, 0.08]])


def _frame(heading: float) -> tuple[np.ndarray, np.ndarray]:
    """(forward, right) unit vectors in (x, z) of a heading."""
    return np.array([np.sin(heading), np.cos(heading)]), np.array([np.cos(heading), -np.sin(heading)])


def car(b, rng: np.random.Generator, centre: np.ndarray, heading: float, y_ground: float,
        first_joined: bool = False) -> float:
    """Add a car centred at world ``centre`` (x, z), its length along ``heading``; returns its length."""
    van = rng.random() < 0.1
    if van:
        length, width, height = rng.uniform(4.6, 5.1), rng.uniform(1.85, 2.0), rng.uniform(1.75, 2.0)
        belt = rng.uniform(1.0, 1.15)
    else:
        length, width, height = rng.uniform(4.2, 4.8), rng.uniform(1.7, 1.9), rng.uniform(1.4, 1.6)
        belt = rng.uniform(0.85, 1.0)
    colour = CAR_COLOURS[rng.integers(len(CAR_COLOURS))] * rng.uniform(0.85, 1.1)
    lift = rng.uniform(0.26, 0.34)          # body bottom above the road
    wheel = rng.uniform(0.6, 0.7)           # wheel diameter
    inset = rng.uniform(0.75, 0.95)         # wheel centre from each end
    facing = 1.0 if rng.random() < 0.5 else -1.0
    params = np.array([*np.clip(colour, 0.02, 0.95), rng.uniform(0, 1000), inset, wheel, facing, lift])
    f, r = _frame(heading)
    # The body up to the bonnet, and a shoulder from behind the bonnet to the tail up to the belt line.
    bonnet = belt - (rng.uniform(0.03, 0.07) if van else rng.uniform(0.08, 0.16))
    bonnet_len = length * (rng.uniform(0.1, 0.15) if van else rng.uniform(0.2, 0.27))
    b.box_world(centre, heading, length, width, y_ground - bonnet, y_ground - lift, CAR, params, joined=first_joined)
    trim = params.copy()
    trim[7] = -1.0  # a trim block: paint only (no arches, lamps or plate)
    b.box_world(centre - f * facing * bonnet_len / 2, heading, length - bonnet_len, width - 0.02, y_ground - belt,
                y_ground - bonnet + 0.01, CAR, trim, joined=True)
    # The glass house sits a little towards the rear; the roof is shorter and narrower.
    cab_len = length * (rng.uniform(0.6, 0.75) if van else rng.uniform(0.5, 0.58))
    shift = -facing * length * (0.02 if van else rng.uniform(0.04, 0.09))
    roof_t = rng.uniform(0.1, 0.16)
    b.box_world(centre + f * shift, heading, cab_len, width * 0.9, y_ground - (height - roof_t),
                y_ground - belt + 0.01, CABIN, params, joined=True)
    b.box_world(centre + f * (shift - facing * 0.04 * length), heading, cab_len * rng.uniform(0.72, 0.82),
                width * 0.82, y_ground - height, y_ground - (height - roof_t) + 0.01, CAR, params, joined=True)
    tyre = np.array([0.05, 0.05, 0.055, params[3], inset, wheel])
    for end in (-1.0, 1.0):  # axle blocks: the tyres seen below the body, and under the car
        b.box_world(centre + f * end * (length / 2 - inset), heading, wheel, width - 0.06, y_ground - wheel,
                    y_ground, WHEEL, tyre, joined=True)
    return length


def tree(b, rng: np.random.Generator, centre: np.ndarray, y_ground: float, big: bool = False,
         leaf_photo: int = -1) -> None:
    """A trunk and a crown of three stacked blocks at world ``centre``; ``big``: a garden or park tree."""
    trunk_h = rng.uniform(2.6, 3.6) if not big else rng.uniform(2.8, 4.5)
    crown = rng.uniform(2.6, 4.6) if not big else rng.uniform(4.0, 7.5)
    crown_h = crown * rng.uniform(0.9, 1.4)
    trunk_w = rng.uniform(0.2, 0.35) * (1.4 if big else 1.0)
    bark = np.array([0.30, 0.22, 0.15]) * rng.uniform(0.6, 1.3)
    b.box_world(centre, rng.uniform(0, np.pi), trunk_w, trunk_w, y_ground - trunk_h - 0.4 * crown_h, y_ground,
                TRUNK, np.array([*bark, rng.uniform(0, 1000)]))
    tint = np.array([0.20, 0.34, 0.12]) * rng.uniform(0.6, 1.25, 3) * rng.uniform(0.7, 1.2)
    if rng.random() < 0.15:  # autumn or a copper beech
        tint = np.array([0.40, 0.25, 0.10]) * rng.uniform(0.7, 1.2, 3)
    leaf = np.r_[np.clip(tint, 0.03, 0.8), rng.uniform(0, 1000), np.zeros(PHOTO - 4), leaf_photo,
                 rng.uniform(1.2, 3.0), rng.uniform(0, 50), 1.0]
    top = y_ground - trunk_h
    yaw = rng.uniform(0, np.pi / 2)
    layers = ((0.55, 0.0, 0.25), (0.88, 0.12, 0.55), (1.0, 0.4, 0.82), (0.62, 0.7, 1.0))
    for j, (w, lo, hi) in enumerate(layers):
        jitter = np.clip(rng.normal(0.0, 0.08 * crown, 2), -0.4, 0.4)
        size = crown * w * rng.uniform(0.9, 1.1)
        b.box_world(centre + jitter, yaw + j * np.pi / 3 + rng.normal(0, 0.1), size, size * rng.uniform(0.85, 1.0),
                    top - hi * crown_h, top - lo * crown_h, CROWN, leaf, joined=True)


HEDGE_HEIGHT_M = (0.7, 1.9)
TALL_HEDGE_HEIGHT_M = (1.6, 3.6)


def hedge(b, rng: np.random.Generator, u0: float, u1: float, v_centre: float, y_ground: float,
          leaf_photo: int = -1, tall: bool = False) -> None:
    """A hedge from street u0 to u1 (pieces of at most 3 m that follow the street) at lateral v_centre,
    HEDGE_HEIGHT_M high, or ``tall``: TALL_HEDGE_HEIGHT_M (the same draw, mapped)."""
    share, depth = rng.random(), rng.uniform(0.5, 1.1)
    lo, hi = TALL_HEDGE_HEIGHT_M if tall else HEDGE_HEIGHT_M
    height = lo + share * (hi - lo)
    tint = np.array([0.15, 0.24, 0.10]) * rng.uniform(0.75, 1.25, 3) * rng.uniform(0.6, 1.1)
    leaf = np.r_[np.clip(tint, 0.03, 0.8), rng.uniform(0, 1000), np.zeros(PHOTO - 4), leaf_photo,
                 rng.uniform(0.8, 2.0), rng.uniform(0, 50), 1.0]
    pieces = max(1, int(np.ceil((u1 - u0) / 3.0)))
    edges = np.linspace(u0, u1, pieces + 1)
    for j, (a, c) in enumerate(zip(edges[:-1], edges[1:])):
        h = height * rng.uniform(0.94, 1.06)
        b.quad_street(a, c, v_centre - depth / 2, v_centre + depth / 2, y_ground - h, y_ground, HEDGE, leaf,
                      joined=j > 0)


def street_light(b, rng: np.random.Generator, centre: np.ndarray, heading: float, towards_road: np.ndarray,
                 y_ground: float) -> None:
    """A pole with an arm reaching ``towards_road`` (unit x, z) and a lamp head at its end."""
    size, height = rng.uniform(0.1, 0.2), rng.uniform(5.0, 8.0)
    shade = rng.uniform(0.3, 0.7)
    params = np.array([shade, shade, shade * rng.uniform(0.95, 1.1), rng.uniform(0, 1000)])
    b.box_world(centre, heading, size, size, y_ground - height, y_ground, POLE, params)
    arm = rng.uniform(0.8, 1.8)
    thick = rng.uniform(0.06, 0.1)
    b.box_world(centre + towards_road * arm / 2, heading + np.pi / 2, arm, thick, y_ground - height,
                y_ground - height + thick, POLE, params, joined=True)
    b.box_world(centre + towards_road * arm, heading, 0.25, 0.45, y_ground - height - 0.05,
                y_ground - height + 0.15, POLE, params, joined=True)


def sign_post(b, rng: np.random.Generator, centre: np.ndarray, heading: float, y_ground: float) -> None:
    """A thin post (5-8 cm) with a sign plate across the street direction."""
    post = rng.uniform(0.05, 0.08)
    height = rng.uniform(2.2, 2.9)
    grey = rng.uniform(0.45, 0.7)
    b.box_world(centre, heading, post, post, y_ground - height, y_ground, POLE,
                np.array([grey, grey, grey, rng.uniform(0, 1000)]))
    plate = rng.uniform(0.45, 0.75)
    colour = [[0.85, 0.85, 0.85], [0.1, 0.25, 0.6], [0.9, 0.75, 0.1], [0.75, 0.1, 0.1]][int(rng.integers(4))]
    b.box_world(centre, heading, 0.03, plate, y_ground - height - 0.05, y_ground - height + plate,
                SIGN, np.array([*colour, rng.uniform(0, 1000), plate]), joined=True)
