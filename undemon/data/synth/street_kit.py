"""Materials of the city and country elements: awnings, signal heads, people, bridges, guard rails,
and the verge and fields beside a country road (numpy).

Same conventions as ``undemon.data.synth.materials``: surface coordinates in metres (``a`` along
the face's edge, ``b`` height above the road; world x, z on top faces), ``fp`` the pixel's
footprint on the surface (metres), ``p`` the prisms' material rows; albedo [n, 3] float32.
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth.kinds import AWNING, BRIDGE, PERSON, RAIL, SIGNAL
from undemon.data.synth.materials import box_coverage, disc_coverage, fade, mix
from undemon.data.synth.noise import fbm, pulse_coverage, value_noise

__all__ = ["KIT_KINDS", "kit_albedo", "verge"]

KIT_KINDS = (AWNING, SIGNAL, PERSON, BRIDGE, RAIL)
_F32 = np.float32
_LAMPS = np.array([[1.0, 0.12, 0.08], [1.0, 0.65, 0.05], [0.1, 1.0, 0.35]], _F32)


def _signal(local, b, fp, p, alen, side, top) -> np.ndarray:
    """A dark housing with three lamps (red, amber, green from the top); the one of slot 4 is on."""
    out = np.broadcast_to(p[:, 0:3], (b.size, 3)).astype(_F32)
    for k in range(3):
        on = (np.abs(p[:, 4] - k) < 0.5)[:, None]
        lamp = np.where(on, _LAMPS[k], _LAMPS[k] * 0.15)
        cov = disc_coverage(local, b, alen / 2, top - 0.17 - 0.32 * k, 0.11, fp) * side
        out = mix(out, lamp, cov)
    return out


def kit_albedo(cls: int, local, a, b, fp, p, alen, side, top, seed: int) -> np.ndarray:
    """Albedo of a hit on one of ``KIT_KINDS`` (``top``: the prism's top above the road, metres)."""
    g = fbm(local + p[:, 3], b, seed + 361 + int(cls), 1.0, 5, fp)
    if cls == SIGNAL:
        return _signal(local, b, fp, p, alen, side, top)
    if cls == AWNING:  # stripes along the street (slot 4: their width)
        stripes = pulse_coverage(a, 2 * p[:, 4], 0.0, p[:, 4], fp)
        return mix(p[:, 0:3] * (0.8 + 0.4 * g)[:, None], np.array([0.9, 0.88, 0.82], _F32), stripes * side)
    if cls == BRIDGE:  # concrete with formwork joints and stains
        joints = np.maximum(pulse_coverage(local, 2.4, 0.0, 0.03, fp), pulse_coverage(b, 1.2, 0.0, 0.03, fp)) * side
        stain = value_noise(local * 0.3 + p[:, 3], b * 0.6, seed + 371)
        alb = p[:, 0:3] * ((0.55 + 0.8 * g) * (0.7 + 0.5 * stain))[:, None]
        return mix(alb, alb * 0.55, joints)
    if cls == RAIL:  # a steel W-beam: a darker groove along its middle
        groove = box_coverage(b, 0.58, 0.65, fp) * side
        alb = p[:, 0:3] * (0.8 + 0.35 * g)[:, None]
        return mix(alb, alb * 0.5, groove)
    return p[:, 0:3] * (0.75 + 0.5 * g)[:, None]   # PERSON: cloth or skin


def verge(u, v, x, z, fp, road, seed: int) -> np.ndarray:
    """Ground beyond a country road's curbs: a gravel shoulder strip, a grass verge to 3-4 m, then
    fields (patches of grass, crops and soil with furrows, tens of metres across)."""
    d = np.maximum(np.maximum(v - road.curb_right, road.curb_left - v), 0.0).astype(_F32)
    g = fbm(x, z, seed + 381, 0.8, 6, fp, gain=0.65)
    gravel = np.array([0.45, 0.43, 0.40], _F32) * (0.6 + 0.8 * g)[:, None]
    grass = np.array([0.20, 0.30, 0.10], _F32) * (0.55 + 0.9 * fbm(x, z, seed + 383, 2.0, 6, fp, gain=0.7))[:, None]
    patch = value_noise(x * 0.015, z * 0.015, seed + 385)
    crops = np.where(patch[:, None] < 0.35, np.array([0.42, 0.36, 0.18], _F32),
                     np.where(patch[:, None] < 0.6, np.array([0.32, 0.24, 0.16], _F32),
                              np.array([0.25, 0.34, 0.12], _F32)))
    furrows = pulse_coverage(x * 0.8 + z * 0.6, 0.9, 0.0, 0.3, fp) * fade(fp, 0.9)
    field = crops * ((0.7 + 0.6 * g) * (1.0 - 0.25 * furrows))[:, None]
    out = mix(gravel, grass, box_coverage(d, 0.5, 1e6, fp))
    return mix(out, field, box_coverage(d, 3.5, 1e6, fp))
