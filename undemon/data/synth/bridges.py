"""Bridges and underpasses over the road, and the auto exposure opening under them.

A bridge is a deck 8-16 m wide (along the road), its underside 4.6-6.0 m above the road, 1.0-1.6 m
thick, with a 1 m parapet, spanning the street 10 m beyond both curbs, on abutment walls beside
the road. An underpass is a covered stretch 25-50 m long (its underside 4.5-5.5 m up) with walls
along both sides. Both are kind ``BRIDGE`` prisms: the deck pieces (at most 5 m along the road
and 6 m across) are exempt from the clearance rule (they are overhead), the walls keep to it.
The sun's shadow map (``undemon.data.synth.shadow``) draws their shadow and darkens the sky light
under the deck; the camera's gain rises under them with a lag (``cover_gain``), as an auto
exposure does, and overshoots when it leaves.
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth.kinds import BRIDGE

__all__ = ["add_bridges", "cover_gain", "OVERHEAD_M"]

OVERHEAD_M = 3.5   # a BRIDGE prism whose underside is this high above the road is overhead
_LAG_S = 0.5       # time constant of the exposure's reaction, seconds


def _concrete(rng: np.random.Generator) -> np.ndarray:
    grey = rng.uniform(0.45, 0.7)
    return np.array([grey, grey * rng.uniform(0.97, 1.0), grey * rng.uniform(0.92, 1.0), rng.uniform(0, 1000)])


def _grid(b, u0: float, u1: float, v0: float, v1: float, y_top: float, y_bottom: float, params: np.ndarray,
          du: float = 5.0, dv: float = 6.0) -> None:
    """Street-following pieces (at most ``du`` x ``dv`` metres) of one slab from (u0, v0) to (u1, v1)."""
    us = np.linspace(u0, u1, max(1, int(np.ceil((u1 - u0) / du))) + 1)
    vs = np.linspace(v0, v1, max(1, int(np.ceil((v1 - v0) / dv))) + 1)
    for a, c in zip(us[:-1], us[1:]):
        for p, q in zip(vs[:-1], vs[1:]):
            b.quad_street(a, c, p, q, y_top, y_bottom, BRIDGE, params)


def _one(b, rng: np.random.Generator, road, u: float, y_ground: float) -> tuple[float, float, float]:
    """One bridge (or underpass) starting at street ``u``; returns (u0, u1, gain under it)."""
    underpass = bool(rng.random() < 0.35)
    width = rng.uniform(25.0, 50.0) if underpass else rng.uniform(8.0, 16.0)
    under = rng.uniform(4.5, 5.5) if underpass else rng.uniform(4.6, 6.0)
    thick = rng.uniform(0.8, 1.2) if underpass else rng.uniform(1.0, 1.6)
    params = _concrete(rng)
    v0, v1 = road.curb_left - 10.0, road.curb_right + 10.0
    _grid(b, u, u + width, v0, v1, y_ground - under - thick, y_ground - under, params)
    if not underpass:  # parapets along both edges of the deck
        for a in (u, u + width - 0.3):
            _grid(b, a, a + 0.3, v0, v1, y_ground - under - thick - 1.0, y_ground - under - thick + 0.01, params)
    wall = rng.uniform(0.6, 1.2)
    for lo, hi in ((road.curb_right + 0.4, road.curb_right + 0.4 + wall), (road.curb_left - 0.4 - wall,
                                                                           road.curb_left - 0.4)):
        _grid(b, u, u + width, lo, hi, y_ground - under + 0.01, y_ground, params, dv=10.0)
    gain = rng.uniform(1.5, 2.2) if underpass else rng.uniform(1.15, 1.5)
    return float(u), float(u + width), float(gain)


def add_bridges(b, rng: np.random.Generator, road, u_lo: float, u_hi: float,
                y_ground: float) -> tuple[tuple[float, float, float], ...]:
    """Bridges and underpasses from 25-110 m ahead on, every 150-450 m; returns their (u0, u1, gain)."""
    covers = []
    u = max(u_lo, 0.0) + rng.uniform(25.0, 110.0)
    while u < u_hi - 60.0:
        covers.append(_one(b, rng, road, u, y_ground))
        u = covers[-1][1] + rng.uniform(150.0, 450.0)
    return tuple(covers)


def cover_gain(times: np.ndarray, cam_u: np.ndarray, covers: tuple[tuple[float, float, float], ...]) -> np.ndarray:
    """[F] exposure factor of each frame: it moves towards a cover's gain while the camera (at arc
    lengths ``cam_u`` [F] m, times ``times`` [F] s) is under it (from 2 m before its start), and
    back to 1 after, with a lag of ``_LAG_S``; causal, so a shorter drive is a prefix."""
    target = np.ones(len(times))
    for u0, u1, gain in covers:
        target = np.where((cam_u >= u0 - 2.0) & (cam_u <= u1), gain, target)
    out = np.ones(len(times))
    for i in range(1, len(times)):
        a = 1.0 - np.exp(-(times[i] - times[i - 1]) / _LAG_S)
        out[i] = out[i - 1] + (target[i] - out[i - 1]) * a
    return out
