"""Object materials: cars (body, glass, wheels), foliage, signs, roofs (numpy).

Each function returns the albedo [n, 3] float32 of hit points at surface coordinates in metres
(``a`` along the face's footprint edge, ``b`` height above the road; on top faces world x and
z), with ``fp`` the pixel's footprint on the surface in metres: features are box filtered, so
they fade rather than alias when they shrink below a pixel. ``p`` are the prisms' material rows
(``undemon.data.synth.props`` documents the car slots), ``alen`` the face's edge length, ``side``
True on vertical faces, ``face`` the footprint edge index (1: the +heading end of a box).
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth.noise import fbm, hash2, pulse_coverage

__all__ = ["box_coverage", "mix", "fade", "disc_coverage", "car_body", "car_glass", "wheel", "foliage", "sign",
           "roof"]

_F32 = np.float32


def box_coverage(x: np.ndarray, lo: float | np.ndarray, hi: float | np.ndarray, fp: np.ndarray) -> np.ndarray:
    """Fraction of [x - fp/2, x + fp/2] inside [lo, hi] (box-filtered step pair)."""
    fp = np.maximum(fp, _F32(1e-6))
    half = fp * _F32(0.5)
    return (np.maximum(np.minimum(x + half, hi) - np.maximum(x - half, lo), _F32(0)) / fp).astype(_F32, copy=False)


def mix(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    w = np.asarray(w, _F32)[..., None] if np.ndim(w) else _F32(w)
    return a + (b - a) * w


def fade(fp: np.ndarray, size: float | np.ndarray) -> np.ndarray:
    """1 while features of ``size`` metres span >= 4 pixels, 0 below 2 pixels."""
    return np.clip(2.0 - 4.0 * fp / size, 0.0, 1.0).astype(_F32)


def disc_coverage(a: np.ndarray, b: np.ndarray, ca: np.ndarray, cb: np.ndarray, radius: np.ndarray | float,
                  fp: np.ndarray) -> np.ndarray:
    """Approximate fraction of a pixel (footprint ``fp``) at (a, b) inside the disc of centre (ca, cb)."""
    d = np.hypot(a - ca, b - cb)
    return np.clip((radius - d) / np.maximum(fp, _F32(1e-6)) + 0.5, 0.0, 1.0).astype(_F32)


def _ends_lamps(a, b, fp, alen, top) -> np.ndarray:
    """Coverage of the two lamps on a car's end face (near its corners, just under the bonnet line)."""
    band = box_coverage(b, top - 0.3, top - 0.1, fp)
    return band * (box_coverage(a, 0.08, 0.42, fp) + box_coverage(a, alen - 0.42, alen - 0.08, fp))


def car_body(a, b, fp, p, alen, side, face, top, seed) -> np.ndarray:
    """Painted body with wheel arches and tyres on its long sides, lamps, grille and plate on its ends."""
    paint = p[:, 0:3]
    body = paint * (0.7 + 0.6 * fbm(a + p[:, 3], b, seed + 21, 1.0, 5, fp, gain=0.6))[:, None]
    inset, diameter, facing, lift = p[:, 4], p[:, 5], p[:, 6], p[:, 7]
    trim = lift < 0                             # the shoulder block: paint, seams and handles only
    long_side = (alen > 2.5) & side
    end = (alen <= 2.5) & side & (b < 1.2) & ~trim     # the end faces of the lower body (not of the roof block)
    r = diameter * 0.5
    arch = np.maximum(disc_coverage(a, b, inset, r, r + 0.07, fp),
                      disc_coverage(a, b, alen - inset, r, r + 0.07, fp)) * (long_side & ~trim)
    rim = np.maximum(disc_coverage(a, b, inset, r, r * 0.58, fp),
                     disc_coverage(a, b, alen - inset, r, r * 0.58, fp)) * long_side
    sill = box_coverage(b, -1.0, lift + 0.08, fp) * side
    seam = pulse_coverage(a, np.maximum(alen, 1.0) / 2, 0.0, 0.02, fp) * box_coverage(b, lift + 0.1, top - 0.05,
                                                                                      fp) * long_side
    handle = (box_coverage(b, top - 0.2, top - 0.14, fp) * (long_side & ~trim)
              * (box_coverage(a, alen * 0.36, alen * 0.42, fp) + box_coverage(a, alen * 0.6, alen * 0.66, fp)))
    albedo = mix(body, body * 0.35, np.clip(sill + seam + handle, 0, 1))
    front = ((face == 1) == (facing > 0)).astype(_F32)
    lamp_colour = (np.array([0.92, 0.90, 0.82], _F32) * front[:, None]
                   + np.array([0.70, 0.06, 0.04], _F32) * (1 - front)[:, None])
    albedo = mix(albedo, lamp_colour, _ends_lamps(a, b, fp, alen, top) * end)
    grille = box_coverage(a, 0.5, alen - 0.5, fp) * box_coverage(b, top - 0.3, top - 0.12, fp) * end * front
    albedo = mix(albedo, np.array([0.06, 0.06, 0.07], _F32), grille)
    plate = box_coverage(a, alen / 2 - 0.26, alen / 2 + 0.26, fp) * box_coverage(b, lift + 0.14, lift + 0.25, fp)
    glyphs = 0.25 + 0.75 * (hash2(np.floor(a / 0.06), np.floor(b / 0.11), seed + 23) > 0.45) * fade(fp, 0.06)
    albedo = mix(albedo, np.array([0.88, 0.88, 0.85], _F32) * glyphs[:, None], plate * end)
    bumper = box_coverage(b, lift, lift + 0.12, fp) * end
    albedo = mix(albedo, albedo * 0.5, bumper)
    tyre = np.array([0.04, 0.04, 0.045], _F32) + np.array([0.4, 0.4, 0.42], _F32) * rim[:, None]
    return mix(albedo, tyre, arch)


def car_glass(a, b, fp, p, alen, side, seed) -> np.ndarray:
    """Glass house: dark glass with sky reflections, body-coloured pillars."""
    body = p[:, 0:3]
    refl = fbm(a * 0.5 + p[:, 3], b * 2.0, seed + 31, 0.8, 4, fp, gain=0.6)
    glass = np.array([0.07, 0.09, 0.12], _F32) * (0.4 + 1.8 * refl)[:, None]
    pillar = (box_coverage(a, -1.0, 0.1, fp) + box_coverage(a, alen - 0.1, alen + 1.0, fp)
              + pulse_coverage(a, np.maximum(alen, 0.5) / 2, -0.05, 0.1, fp) * (alen > 2.0))
    return mix(glass, body * 0.9, np.clip(pillar, 0, 1) * side)


def wheel(a, b, fp, p, alen, side, seed) -> np.ndarray:
    """Axle block: on its outer faces a tyre with a rim, dark elsewhere (under the car)."""
    d = p[:, 5]
    outer = (alen < 1.0) & side
    r = d * 0.5
    tyre_c = disc_coverage(a, b, r, r, r, fp) * outer
    rim = disc_coverage(a, b, r, r, r * 0.58, fp) * outer
    spokes = 0.75 + 0.25 * pulse_coverage(np.arctan2(b - r, a - r) * 1.6, 1.0, 0.0, 0.5, fp / np.maximum(r, 0.1))
    base = np.array([0.015, 0.015, 0.017], _F32)
    out = mix(np.broadcast_to(base, (a.size, 3)), np.array([0.05, 0.05, 0.055], _F32), tyre_c)
    return mix(out, np.array([0.45, 0.45, 0.47], _F32) * spokes[:, None], rim)


def foliage(a, b, fp, p, seed, photo: np.ndarray | None = None) -> np.ndarray:
    """Leaves: clumps and gaps (dark) at several scales; ``photo`` [n] (or None): a leafy photo's
    luminance relative to its mean, multiplied in."""
    an = a + p[:, 3]
    clumps = fbm(an, b, seed + 321, 0.7, 3, fp, gain=0.6)
    leaves = fbm(an * 1.3, b * 1.3, seed + 323, 4.0, 4, fp, gain=0.7)
    shade = np.clip((clumps - 0.28) * 2.4, 0.12, 1.3) * np.clip(0.35 + 1.3 * leaves, 0.2, 1.5)
    if photo is not None:
        shade = shade * np.clip(photo, 0.2, 2.5)
    return p[:, 0:3] * shade[:, None]


def sign(a, b, fp, p, alen, side, top, seed) -> np.ndarray:
    """A sign plate (its top at height ``top``): a white rim round a coloured field with a pale
    symbol on its two broad faces; grey on its thin edges and top."""
    plate = p[:, 4]
    face_on = ((alen > 0.2) & side).astype(_F32)
    inner = box_coverage(a, 0.05, alen - 0.05, fp) * box_coverage(b, top - plate + 0.05, top - 0.05, fp)
    symbol = (fbm(a * 3 + p[:, 3], b * 3, seed + 341, 1.0, 2, fp) > 0.55) * fade(fp, 0.1)
    field = mix(p[:, 0:3], np.array([0.9, 0.9, 0.9], _F32), symbol * 0.8)
    out = mix(np.broadcast_to(np.array([0.9, 0.9, 0.88], _F32), (a.size, 3)), field, inner)
    return mix(np.broadcast_to(np.array([0.5, 0.5, 0.5], _F32), (a.size, 3)), out, face_on)


def roof(a, b, fp, p, seed) -> np.ndarray:
    """Roof tiles: courses of 0.3 m with dark joints and varied tiles."""
    joints = pulse_coverage(b, 0.3, 0.0, 0.04, fp)
    tone = 0.8 + 0.4 * hash2(np.floor((a + p[:, 3]) / 0.35), np.floor(b / 0.3), seed + 351) * fade(fp, 0.3)
    g = fbm(a + p[:, 3], b, seed + 353, 0.5, 4, fp)
    alb = p[:, 0:3] * (tone * (0.6 + 0.8 * g))[:, None]
    return mix(alb, alb * 0.45, joints)
