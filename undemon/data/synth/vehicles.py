"""Large vehicles built from vertical prisms: high-roof vans, box trucks, buses and semi-trailers.

Like ``undemon.data.synth.props``, each function adds the prisms of one vehicle to a scene
builder (``street_parts._Builder``), all but the first ``joined`` to it, and returns its (length,
width) in metres. World y is down; ``y_ground`` is the road plane; ``centre`` is the footprint's
centre (x, z) and ``heading`` its long axis (the nose at the +heading end). Sizes (metres):

- van: 5.0-6.2 long, 2.0-2.1 wide, 2.3-2.8 high (a delivery van with a high roof);
- box truck: a cab 1.9-2.3 long (2.6-3.0 high) and a box 4.5-7.0 long, 2.45-2.55 wide, 3.3-3.9 high;
- bus: 10-12.5 long, 2.5-2.55 wide, 3.0-3.3 high, a band of windows from 1.0 m up;
- semi-trailer: a tractor cab and a trailer 11-13.6 long, 2.5-2.55 wide, 3.8-4.0 high, its floor
  1.1-1.3 m above the road (the road and the wheels seen under it).

Material rows are the car rows of ``props`` with slot 7 = -1 (paint only: no arches or lamps).
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth.kinds import CABIN, CAR, WHEEL

__all__ = ["large_vehicle", "van", "box_truck", "bus", "trailer", "LARGE_KINDS"]

LARGE_KINDS = ("van", "box_truck", "bus", "trailer")
_PAINTS = np.array([[0.92, 0.92, 0.90], [0.85, 0.84, 0.80], [0.75, 0.12, 0.10], [0.15, 0.30, 0.60],
                    [0.95, 0.80, 0.15], [0.30, 0.45, 0.30], [0.55, 0.56, 0.58], [0.20, 0.20, 0.22]])


def _paint(rng: np.random.Generator) -> np.ndarray:
    """A paint-only material row (r, g, b, noise offset, inset, wheel, facing, -1)."""
    colour = _PAINTS[rng.integers(len(_PAINTS))] * rng.uniform(0.85, 1.08)
    return np.array([*np.clip(colour, 0.02, 0.95), rng.uniform(0, 1000), 1.0, 0.9, 1.0, -1.0])


def _frame(heading: float) -> np.ndarray:
    return np.array([np.sin(heading), np.cos(heading)])


def _wheels(b, centre: np.ndarray, heading: float, at: tuple[float, ...], width: float, diameter: float,
            y_ground: float) -> None:
    """Axle blocks (tyres) at the distances ``at`` (metres, +: towards the nose) from ``centre``."""
    tyre = np.array([0.05, 0.05, 0.055, 0.0, 0.9, diameter])
    for d in at:
        b.box_world(centre + _frame(heading) * d, heading, diameter, width - 0.08, y_ground - diameter, y_ground,
                    WHEEL, tyre, joined=True)


def van(b, rng: np.random.Generator, centre: np.ndarray, heading: float, y_ground: float) -> tuple[float, float]:
    """A high-roof delivery van: body, windscreen and side windows at the front, a tall cargo box."""
    length, width, height = rng.uniform(5.0, 6.2), rng.uniform(2.0, 2.1), rng.uniform(2.3, 2.8)
    p = _paint(rng)
    f = _frame(heading)
    b.box_world(centre, heading, length, width, y_ground - height, y_ground - 0.35, CAR, p)
    cab = rng.uniform(1.2, 1.6)  # the glass: a band near the nose, a little inside the body
    b.box_world(centre + f * (length / 2 - cab / 2 - 0.35), heading, cab, width + 0.02, y_ground - height + 0.35,
                y_ground - 1.15, CABIN, p, joined=True)
    _wheels(b, centre, heading, (length / 2 - 0.9, -(length / 2 - 1.0)), width, 0.7, y_ground)
    return length, width


def box_truck(b, rng: np.random.Generator, centre: np.ndarray, heading: float,
              y_ground: float) -> tuple[float, float]:
    """A rigid truck: a cab with a windscreen and a separate cargo box behind it."""
    cab_len, box_len = rng.uniform(1.9, 2.3), rng.uniform(4.5, 7.0)
    width, height, cab_h = rng.uniform(2.45, 2.55), rng.uniform(3.3, 3.9), rng.uniform(2.6, 3.0)
    length = cab_len + 0.3 + box_len
    f = _frame(heading)
    nose = centre + f * length / 2
    p_box, p_cab = _paint(rng), _paint(rng)
    b.box_world(nose - f * (cab_len + 0.3 + box_len / 2), heading, box_len, width, y_ground - height,
                y_ground - 1.0, CAR, p_box)
    b.box_world(nose - f * cab_len / 2, heading, cab_len, width - 0.1, y_ground - cab_h, y_ground - 0.45, CAR, p_cab,
                joined=True)
    b.box_world(nose - f * 0.55, heading, 1.0, width - 0.06, y_ground - cab_h + 0.25, y_ground - 1.6, CABIN, p_cab,
                joined=True)
    b.box_world(nose - f * (cab_len + 0.15), heading, 0.3, 0.9, y_ground - 1.3, y_ground - 0.6, CAR, p_cab,
                joined=True)  # the frame between the cab and the box
    _wheels(b, centre, heading, (length / 2 - 1.2, -(length / 2 - 1.5)), width, 0.95, y_ground)
    return length, width


def bus(b, rng: np.random.Generator, centre: np.ndarray, heading: float, y_ground: float) -> tuple[float, float]:
    """A city bus: a painted lower body, a band of windows from 1.0 m up, a painted roof band."""
    length, width, height = rng.uniform(10.0, 12.5), rng.uniform(2.5, 2.55), rng.uniform(3.0, 3.3)
    p = _paint(rng)
    b.box_world(centre, heading, length, width, y_ground - 1.05, y_ground - 0.3, CAR, p)
    b.box_world(centre, heading, length - 0.1, width - 0.04, y_ground - height + 0.45, y_ground - 1.04, CABIN, p,
                joined=True)
    b.box_world(centre, heading, length, width, y_ground - height, y_ground - height + 0.46, CAR, p, joined=True)
    _wheels(b, centre, heading, (length / 2 - 2.6, -(length / 2 - 3.2)), width, 1.0, y_ground)
    return length, width


def trailer(b, rng: np.random.Generator, centre: np.ndarray, heading: float,
            y_ground: float) -> tuple[float, float]:
    """A semi-trailer truck: a tractor cab in front of a long box trailer raised on its wheels."""
    cab_len, trailer_len = rng.uniform(2.2, 2.6), rng.uniform(11.0, 13.6)
    width, height = rng.uniform(2.5, 2.55), rng.uniform(3.8, 4.0)
    floor = rng.uniform(1.1, 1.3)
    length = cab_len + 0.6 + trailer_len
    f = _frame(heading)
    nose = centre + f * length / 2
    p_trailer, p_cab = _paint(rng), _paint(rng)
    t_centre = nose - f * (cab_len + 0.6 + trailer_len / 2)
    b.box_world(t_centre, heading, trailer_len, width, y_ground - height, y_ground - floor, CAR, p_trailer)
    b.box_world(nose - f * cab_len / 2, heading, cab_len, width - 0.05, y_ground - 3.1, y_ground - 0.5, CAR, p_cab,
                joined=True)
    b.box_world(nose - f * 0.55, heading, 1.0, width - 0.02, y_ground - 2.8, y_ground - 1.8, CABIN, p_cab,
                joined=True)
    _wheels(b, centre, heading, (length / 2 - 1.3, length / 2 - cab_len - 1.0), width, 1.0, y_ground)
    _wheels(b, t_centre, heading, (-(trailer_len / 2 - 1.5), -(trailer_len / 2 - 2.9)), width, 1.0, y_ground)
    return length, width


_BUILDERS = {"van": van, "box_truck": box_truck, "bus": bus, "trailer": trailer}


def large_vehicle(b, rng: np.random.Generator, centre: np.ndarray, heading: float, y_ground: float,
                  kind: str | None = None) -> tuple[float, float]:
    """One of ``LARGE_KINDS`` (``kind``, or drawn: vans 40%, box trucks 30%, buses 15%, trailers 15%)."""
    if kind is None:
        kind = LARGE_KINDS[int(np.searchsorted([0.4, 0.7, 0.85], rng.random(), side="right"))]
    return _BUILDERS[kind](b, rng, centre, heading, y_ground)
