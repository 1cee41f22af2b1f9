"""Pedestrians and cyclists built from vertical prisms (simple articulated box figures).

A pedestrian (1.55-1.95 m tall): two legs in a stride (one forward, one back along the walking
direction), a torso, two arms, a head. A cyclist: two thin wheels 1.0-1.15 m apart (0.66 m),
a frame bar and a rider (legs, a torso leaning forward in two steps, a head) 1.6-1.8 m above
the road. Every part is kind ``PERSON`` (its r, g, b slots: trousers, shirt or skin) but the
bicycle's (``POLE``). Functions add the prisms to a scene builder (``street_parts._Builder``), all but
the first ``joined``, and return the (length, width) of the figure's footprint, metres.
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth.kinds import PERSON, POLE

__all__ = ["pedestrian", "cyclist"]

_CLOTHES = np.array([[0.12, 0.12, 0.15], [0.20, 0.25, 0.45], [0.55, 0.15, 0.12], [0.75, 0.72, 0.65],
                     [0.30, 0.35, 0.25], [0.85, 0.85, 0.85], [0.45, 0.30, 0.20], [0.60, 0.55, 0.20]])
_SKIN = np.array([[0.85, 0.68, 0.55], [0.62, 0.45, 0.33], [0.40, 0.28, 0.20]])


def _row(rng: np.random.Generator, colour: np.ndarray) -> np.ndarray:
    return np.array([*np.clip(colour * rng.uniform(0.85, 1.1), 0.02, 0.95), rng.uniform(0, 1000)])


def _forward(heading: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([np.sin(heading), np.cos(heading)]), np.array([np.cos(heading), -np.sin(heading)])


def pedestrian(b, rng: np.random.Generator, centre: np.ndarray, heading: float, y_ground: float) -> tuple[float, float]:
    """A walking figure at world ``centre`` (x, z) facing ``heading``."""
    tall = rng.uniform(1.55, 1.95)
    f, r = _forward(heading)
    legs, shirt = _row(rng, _CLOTHES[rng.integers(8)]), _row(rng, _CLOTHES[rng.integers(8)])
    skin = _row(rng, _SKIN[rng.integers(3)])
    hip, shoulder, stride = 0.52 * tall, 0.82 * tall, rng.uniform(0.0, 0.28)
    width = 0.24 * tall
    for j, side in enumerate((-1.0, 1.0)):
        b.box_world(centre + f * side * stride / 2 + r * side * width * 0.22, heading, 0.16, 0.14, y_ground - hip,
                    y_ground, PERSON, legs, joined=j > 0)
    b.box_world(centre, heading, 0.24, width, y_ground - shoulder, y_ground - hip + 0.05, PERSON, shirt, joined=True)
    for side in (-1.0, 1.0):
        b.box_world(centre - f * side * stride / 3 + r * side * (width / 2 + 0.05), heading, 0.1, 0.09,
                    y_ground - shoulder + 0.02, y_ground - hip + 0.08, PERSON, shirt, joined=True)
    b.box_world(centre, heading, 0.2, 0.17, y_ground - tall, y_ground - shoulder - 0.02, PERSON, skin, joined=True)
    return 0.3 + stride, width + 0.2


def cyclist(b, rng: np.random.Generator, centre: np.ndarray, heading: float, y_ground: float) -> tuple[float, float]:
    """A bicycle and its rider at world ``centre`` (x, z), riding towards ``heading``."""
    f, _ = _forward(heading)
    base = rng.uniform(1.0, 1.15)
    grey = rng.uniform(0.1, 0.6)
    metal = np.array([grey, grey, grey * 1.05, rng.uniform(0, 1000)])
    for j, end in enumerate((-0.5, 0.5)):
        b.box_world(centre + f * end * base, heading, 0.66, 0.05, y_ground - 0.66, y_ground, POLE, metal,
                    joined=j > 0)
    b.box_world(centre, heading, base * 0.7, 0.06, y_ground - 0.8, y_ground - 0.5, POLE, metal, joined=True)
    legs, shirt = _row(rng, _CLOTHES[rng.integers(8)]), _row(rng, _CLOTHES[rng.integers(8)])
    skin = _row(rng, _SKIN[rng.integers(3)])
    top = rng.uniform(1.6, 1.8)
    b.box_world(centre - f * 0.1, heading, 0.35, 0.3, y_ground - 1.0, y_ground - 0.35, PERSON, legs, joined=True)
    b.box_world(centre - f * 0.12, heading, 0.3, 0.36, y_ground - 1.3, y_ground - 0.98, PERSON, shirt, joined=True)
    b.box_world(centre + f * 0.05, heading, 0.3, 0.34, y_ground - top + 0.24, y_ground - 1.28, PERSON, shirt,
                joined=True)
    b.box_world(centre + f * 0.15, heading, 0.2, 0.17, y_ground - top, y_ground - top + 0.23, PERSON, skin,
                joined=True)
    return base + 0.66, 0.6
