"""Sun shadows and contact darkening on the road, as a map in street coordinates (numpy + OpenCV).

Each prism's shadow on the road plane is the region its solid sweeps when moved along the sun's
rays down to the road: the convex hull of its footprint shifted by ``h * offset`` for its bottom
and top heights ``h`` (``offset`` = the horizontal shift of a shadow per metre of height). The
hulls are drawn, in street coordinates (u along, v across, 0.1 m cells), into a map of the lit
fraction, softened by a penumbra of a few centimetres. A second map darkens the road under and
next to objects standing on it (the sky they hide: under a car's body, at a wall's foot). Both
are fixed in the world, so every view of a road point sees the same light (stereo and temporal
photo-consistency are kept).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from undemon.data.synth.kinds import BRIDGE, BUILDING, CAR, WHEEL

__all__ = ["ShadowMap", "make_shadow_map", "RES_M", "V_RANGE_M"]

RES_M = 0.1
V_RANGE_M = 45.0
_SHIFT = 2  # sub-cell bits of cv2.fillPoly


@dataclass(frozen=True)
class ShadowMap:
    """``sun`` [nu, nv] uint8: lit fraction x 255; ``ambient`` [nu, nv] uint8: sky visibility x 255."""

    u0: float
    v0: float
    res: float
    sun: np.ndarray
    ambient: np.ndarray

    def lookup(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lit fraction, sky visibility) float32 in [0, 1] at street coordinates (u, v) (bilinear)."""
        nu, nv = self.sun.shape
        fu = np.clip((np.asarray(u, np.float32) - self.u0) / self.res, 0, nu - 1.001)
        fv = np.clip((np.asarray(v, np.float32) - self.v0) / self.res, 0, nv - 1.001)
        iu, iv = fu.astype(np.int64), fv.astype(np.int64)
        wu, wv = fu - iu, fv - iv
        out = []
        for g in (self.sun, self.ambient):
            flat = g.ravel()
            i = iu * nv + iv
            a, b = flat[i].astype(np.float32), flat[i + 1].astype(np.float32)
            c, d = flat[i + nv].astype(np.float32), flat[i + nv + 1].astype(np.float32)
            out.append(((a + (b - a) * wv) * (1 - wu) + (c + (d - c) * wv) * wu) * np.float32(1 / 255))
        return out[0], out[1]


def _hull(points: np.ndarray) -> np.ndarray:
    return cv2.convexHull(points.astype(np.float32)).reshape(-1, 2).astype(np.float64)


def _densify(poly: np.ndarray, step: float) -> np.ndarray:
    """The closed polygon ``poly`` [K, 2] with points at most ``step`` metres apart along its edges."""
    seg = np.roll(poly, -1, axis=0) - poly
    n = np.maximum(1, np.ceil(np.linalg.norm(seg, axis=1) / step).astype(np.int64))
    if np.all(n == 1):
        return poly
    k = np.repeat(np.arange(len(poly)), n)
    f = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    return poly[k] + seg[k] * (f / n[k])[:, None]


def make_shadow_map(street, uv, corners: np.ndarray, y_top: np.ndarray, y_bottom: np.ndarray, kind: np.ndarray,
                    sun_dir: np.ndarray, ground_y: float, res: float = RES_M) -> ShadowMap:
    """The shadow and sky-visibility maps of the prisms (``corners`` [N, 4, 2] world x, z) over the street."""
    u0, u1 = float(street.u[0]), float(street.u[-1])
    nu = int(np.ceil((u1 - u0) / res)) + 2
    nv = int(np.ceil(2 * V_RANGE_M / res)) + 2
    v0 = -V_RANGE_M
    up = max(-float(sun_dir[1]), 0.05)
    offset = -np.asarray(sun_dir, np.float64)[[0, 2]] / up      # shadow shift per metre of height, (x, z)
    h_top = ground_y - np.asarray(y_top, np.float64)
    h_bottom = ground_y - np.asarray(y_bottom, np.float64)
    lit = np.full((nu, nv), 255, np.uint8)
    touch = np.zeros((nu, nv), np.uint8)
    scale = float(1 << _SHIFT) / res

    centre = corners.mean(axis=1)
    cu, cv = uv.lookup(centre[:, 0], centre[:, 1])
    near = np.flatnonzero((np.abs(cv) < V_RANGE_M + 30.0) & (cu > u0 - 30.0) & (cu < u1 + 30.0))
    reach = 40.0 / max(float(np.linalg.norm(offset)), 1e-6)  # heights beyond this cast 40 m shadows
    lo = np.minimum(np.maximum(h_bottom, 0.0), reach)
    hi = np.minimum(np.maximum(h_top, 0.0), reach)
    shadows, feet, tones = [], [], []
    for n in near:
        foot = corners[n]
        shadows.append(_densify(_hull(np.concatenate([foot + offset * lo[n], foot + offset * hi[n]])), 2.0))
        if h_bottom[n] < 0.7 and kind[n] in (CAR, WHEEL) or (h_bottom[n] < 0.05 and kind[n] != BUILDING):
            feet.append(_densify(foot, 1.0))
            tones.append(255)
        elif h_bottom[n] < 0.05:  # a facade: a lighter darkening at its foot
            feet.append(_densify(foot, 1.0))
            tones.append(160)
        elif kind[n] == BRIDGE:  # a deck over the road hides most of the sky from the road under it
            feet.append(_densify(foot, 1.0))
            tones.append(210)
    # One street-coordinate look-up for all polygon points, then one fill per polygon.
    polys = shadows + feet
    if polys:
        pts = np.concatenate(polys)
        u, v = uv.lookup(pts[:, 0], pts[:, 1])
        cells = np.round(np.stack([(v - v0) * scale, (u - u0) * scale], axis=1)).astype(np.int32)
        ends = np.cumsum([len(q) for q in polys])
        cells = np.split(cells, ends[:-1])
        for c in cells[:len(shadows)]:
            cv2.fillPoly(lit, [c], 0, lineType=cv2.LINE_8, shift=_SHIFT)
        for c, tone in zip(cells[len(shadows):], tones):
            cv2.fillPoly(touch, [c], tone, lineType=cv2.LINE_8, shift=_SHIFT)
    lit = cv2.GaussianBlur(lit, (0, 0), 0.6)
    occl = cv2.GaussianBlur(touch, (0, 0), 3.5).astype(np.float32)
    ambient = np.clip(255.0 - 0.8 * occl, 0, 255).astype(np.uint8)
    return ShadowMap(u0=u0, v0=v0, res=res, sun=lit, ambient=ambient)
