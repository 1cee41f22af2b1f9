"""Exact ray casting of a street scene for a camera in any orientation (numpy, vectorised).

Every solid is a vertical prism. A pixel's ray ``origin + t * ray`` (``t`` = camera depth, the
ray's camera-z component is 1) meets a prism where its horizontal part is inside the footprint
(a 2-D Cyrus-Beck clip, per pixel) and its height is between the prism's top and bottom; the hit
is the smallest such ``t``. The candidates of each image column are the prisms that meet the
horizontal wedge swept by that column's rays (for a yaw-only camera the wedge is one direction;
small pitch and roll widen it a little). A candidate that surely covers every pixel of the
column at a horizontal distance below another candidate's nearest point hides that one, which
is dropped (a conservative, exact test). Rays that hit nothing and point down meet the road
plane; the rest see the sky.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from undemon.data.synth.scene import GROUND, SKY, Scene

__all__ = ["Hits", "trace", "pixel_rays"]

_NEAR = 0.05  # metres
_MAX_BANDS = 16  # row bands with their own candidate lists (a car hides what is behind it in the low rows only)
_MIN_BAND_ROWS = 32  # thinner bands cost more in per-candidate overhead than they save (measured at 128 and 375 rows)


@dataclass
class Hits:
    """Per pixel [H, W]: camera depth (inf = sky), class, prism index (-1: road/sky), face.

    ``face``: 0..3 = side edge e of the footprint (corner e -> e+1), 4 = top, 5 = bottom,
    -1 = road or sky. World points are ``origin + depth * rays[r, c]``, with ``rays`` [H, W, 3]
    the world direction of camera depth 1 of each pixel.
    """

    depth: np.ndarray
    kind: np.ndarray
    obj: np.ndarray
    face: np.ndarray
    origin: np.ndarray   # [3] camera centre, world
    rays: np.ndarray     # [H, W, 3] world ray per unit camera depth

    def ray(self, flat_idx: np.ndarray) -> np.ndarray:
        """[n, 3] unnormalised world ray directions of the pixels ``flat_idx`` (row-major)."""
        return self.rays.reshape(-1, 3)[flat_idx]

    def point(self, flat_idx: np.ndarray) -> np.ndarray:
        """[n, 3] world hit points of the pixels ``flat_idx`` (finite depth only)."""
        return self.origin[None, :] + self.depth.ravel()[flat_idx, None] * self.ray(flat_idx)


def pixel_rays(pose: np.ndarray, fx: float, fy: float, cx: float, cy: float, xs: np.ndarray,
               ys: np.ndarray) -> np.ndarray:
    """[H, W, 3] world directions R @ ((x - cx) / fx, (y - cy) / fy, 1) of the pixel grid ``ys`` x ``xs``."""
    R = np.asarray(pose, dtype=np.float64)[:3, :3]
    xn = (np.asarray(xs, np.float64) - cx) / fx
    yn = (np.asarray(ys, np.float64) - cy) / fy
    return (R[:, 0][None, None, :] * xn[None, :, None] + R[:, 1][None, None, :] * yn[:, None, None]
            + R[:, 2][None, None, :])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the 2-D cross product a x b over the last axis (x, z components)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _column_wedges(rays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(left [W, 2], right [W, 2]) unit horizontal directions bounding each column's rays.

    A column's horizontal directions are a linear function of the row, so the two end rows bound them.
    """
    a, b = rays[0][:, [0, 2]], rays[-1][:, [0, 2]]
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    swap = (_cross(a, b) < 0)[:, None]   # a x b < 0 (x right, z forward, seen from above): b is right of a
    return np.where(swap, a, b), np.where(swap, b, a)


def _in_wedge(rel: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """[W, M] True where footprints (corners ``rel`` [M, 4, 2] from the camera) may meet the wedges (conservative)."""
    c_left = _cross(rel[None], left[:, None, None, :])      # >= 0: right of the left bound
    c_right = _cross(right[:, None, None, :], rel[None])    # >= 0: left of the right bound
    return ~((c_left < 0).all(axis=2) | (c_right < 0).all(axis=2))


def _wedge_overlap(rel: np.ndarray, normals: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """[W, M] True where footprints (corners ``rel`` [M, 4, 2] from the camera) meet the wedges.

    The same set as ``_in_wedge`` (up to footprints that only touch a bound), by angular
    intervals: a convex footprint that does not contain the camera spans the angles from its
    smallest to its largest corner angle; a footprint spanning more than pi (around the camera)
    or containing it meets every wedge.
    """
    ref = left[len(left) // 2] + right[len(right) // 2]
    ref = ref / np.linalg.norm(ref)

    def angle(v: np.ndarray) -> np.ndarray:
        return np.arctan2(_cross(ref, v), v[..., 0] * ref[0] + v[..., 1] * ref[1])

    corner = angle(rel)                                           # [M, 4]
    lo, hi = corner.min(axis=1), corner.max(axis=1)
    inside = (np.einsum("mec,mec->me", normals, rel) >= 0).all(axis=1)
    wide = inside | (hi - lo > np.pi)
    lo, hi = np.where(wide, -np.inf, lo - 1e-9), np.where(wide, np.inf, hi + 1e-9)
    a, b = angle(left), angle(right)
    c_lo, c_hi = np.minimum(a, b)[:, None], np.maximum(a, b)[:, None]
    return (hi[None, :] >= c_lo) & (lo[None, :] <= c_hi)


def _entry_distance(rel: np.ndarray, normals: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Entry horizontal distances [P] of unit directions [P, 2] into footprints (``rel``, ``normals`` [P, 4, 2]);
    inf where the direction misses."""
    num = np.einsum("pec,pec->pe", normals, rel)                # [P, 4], n . (corner - origin)
    den = np.einsum("pc,pec->pe", direction, normals)           # [P, 4]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
    t_in = np.where(den < 0, t, -np.inf).max(axis=1)
    t_out = np.where(den > 0, t, np.inf).min(axis=1)
    blocked = ((den == 0) & (num < 0)).any(axis=1)
    hit = (t_out > np.maximum(t_in, 0.0)) & ~blocked & (t_in > -np.inf)
    return np.where(hit, np.maximum(t_in, 0.0), np.inf)


def _candidates(scene: Scene, origin: np.ndarray, rays: np.ndarray, cam_y: float,
                bands: list[tuple[int, int]]) -> list[np.ndarray]:
    """Per row band (r0, r1): [W, K] prism indices (-1 = none) that may be the first hit of some
    pixel of each column's rows r0..r1-1, nearest first."""
    left, right = _column_wedges(rays)
    rel_all = scene.corners - origin[None, None, :]
    # Whole-image prefilter: the wedge from the leftmost to the rightmost column bound.
    idx = np.nonzero(_in_wedge(rel_all, left[:1], right[-1:])[0])[0]
    W = rays.shape[1]
    if idx.size == 0:
        return [np.full((W, 0), -1) for _ in bands]
    rel = rel_all[idx]
    normals = scene.normals[idx]
    meets = _wedge_overlap(rel, normals, left, right)             # [W, M]
    # Nearest horizontal distance from the camera to each footprint (a lower bound on any entry),
    # and the farthest (its farthest corner: an upper bound on any exit).
    a, b = rel, np.roll(rel, -1, axis=1)
    ab = b - a
    s = np.clip(-np.sum(a * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-12), 0.0, 1.0)
    nearest = np.linalg.norm(a + s[..., None] * ab, axis=2).min(axis=1)          # [M]
    inside = (np.einsum("mec,mec->me", normals, rel) >= 0).all(axis=1)
    nearest = np.where(inside, 0.0, nearest)
    farthest = np.linalg.norm(rel, axis=2).max(axis=1)
    # Covering: both bounding directions enter the footprint, so every ray between them does, at a
    # horizontal distance <= the larger entry (entry distance is convex in the direction); and
    # every pixel of the column then meets the side face at that distance.
    pw, pm = np.nonzero(meets)                                    # only the (column, prism) pairs that meet
    s_pair = np.maximum(_entry_distance(rel[pm], normals[pm], left[pw]),
                        _entry_distance(rel[pm], normals[pm], right[pw]))
    near_p, far_p = nearest[pm], farthest[pm]
    top, bottom = scene.y_top[idx][pm], scene.y_bottom[idx][pm]
    grounded = bottom >= scene.ground_y - 1e-9
    finite = np.isfinite(s_pair) & (s_pair > _NEAR)
    horiz = np.linalg.norm(rays[..., [0, 2]], axis=2)
    slope = rays[..., 1] / horiz                                  # [H, W] world y per horizontal metre
    out = []
    for r0, r1 in bands:
        lo_slope, hi_slope = slope[r0:r1].min(axis=0)[pw], slope[r0:r1].max(axis=0)[pw]
        with np.errstate(invalid="ignore"):
            above_top = np.minimum(cam_y, cam_y + s_pair * lo_slope) >= top
            below_bottom = grounded | (np.maximum(cam_y, cam_y + s_pair * hi_slope) <= bottom)
        covers = finite & above_top & below_bottom
        cover_at = np.full(W, np.inf)
        np.minimum.at(cover_at, pw[covers], s_pair[covers])
        # Every ray of the band passes above the prism's top or below its bottom over [nearest, farthest].
        over = cam_y + np.maximum(near_p * hi_slope, far_p * hi_slope) < top - 1e-9
        under = cam_y + np.minimum(near_p * lo_slope, far_p * lo_slope) > bottom + 1e-9
        sel = np.flatnonzero(~over & ~under & (near_p <= cover_at[pw]))
        if sel.size == 0:
            out.append(np.full((W, 0), -1))
            continue
        sel = sel[np.lexsort((pm[sel], near_p[sel], pw[sel]))]
        cols = pw[sel]
        count = np.bincount(cols, minlength=W)
        start = np.concatenate([[0], np.cumsum(count)[:-1]])
        rank = np.arange(sel.size) - start[cols]
        cand = np.full((W, int(count.max())), -1)
        cand[cols, rank] = idx[pm[sel]]
        out.append(cand)
    return out


def _hit_band(scene: Scene, origin_y: float, rays: np.ndarray, inv_y: np.ndarray, num_all: np.ndarray, rows: slice,
              obj: np.ndarray, best: np.ndarray, best_obj: np.ndarray, best_face: np.ndarray) -> None:
    """Clip the rays [H, W, 3] of the row band ``rows`` against its candidates ``obj`` [W, K].

    ``inv_y`` [H, W]: 1 / the rays' y component; ``num_all`` [N, 4]: each prism's edge normals
    dotted with the corners relative to the camera. The nearest hit so far, its prism and face
    are kept in ``best`` (camera depth, metres), ``best_obj`` and ``best_face`` [H, W], in place.
    """
    hx, hy, hz = rays[..., 0], rays[..., 1], rays[..., 2]
    for k in range(obj.shape[1]):
        cols = np.nonzero(obj[:, k] >= 0)[0]
        if cols.size == 0:
            continue
        sl = slice(int(cols[0]), int(cols[-1]) + 1)   # contiguous range; columns without a candidate are masked
        present = obj[sl, k] >= 0
        o = np.maximum(obj[sl, k], 0)
        n = scene.normals[o]                            # [w, 4, 2]
        num = num_all[o]                                # [w, 4]
        ax, az, ay = hx[rows, sl], hz[rows, sl], hy[rows, sl]
        t_in = np.full(ax.shape, -np.inf)
        t_out = np.full(ax.shape, np.inf)
        edge = np.zeros(ax.shape, np.int8)
        ok = np.broadcast_to(present[None, :], ax.shape).copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            for e in range(4):
                den = ax * n[None, :, e, 0] + az * n[None, :, e, 1]
                t = num[None, :, e] / den
                enter = (den < 0) & (t > t_in)
                np.copyto(t_in, t, where=enter)
                np.copyto(edge, np.int8(e), where=enter)
                np.minimum(t_out, np.where(den > 0, t, np.inf), out=t_out)
                ok &= ~((den == 0) & (num[None, :, e] < 0))
        iy = inv_y[rows, sl]
        t1 = (scene.y_top[o] - origin_y)[None, :] * iy
        t2 = (scene.y_bottom[o] - origin_y)[None, :] * iy
        lo, hi = np.minimum(t1, t2), np.maximum(t1, t2)
        z_in = np.maximum(t_in, _NEAR)
        zs = np.maximum(z_in, lo)
        view = best[rows, sl]
        hit = ok & (t_in > -np.inf) & (zs <= np.minimum(t_out, hi)) & (zs < view) & (t_out > z_in)
        np.copyto(view, zs, where=hit)
        np.copyto(best_obj[rows, sl], np.broadcast_to(o[None, :], hit.shape), where=hit)
        face = np.where(lo > z_in, np.where(ay > 0, 4, 5), edge).astype(np.int8)
        np.copyto(best_face[rows, sl], face, where=hit)


def trace(scene: Scene, pose: np.ndarray, fx: float, fy: float, cx: float, cy: float,
          xs: np.ndarray, ys: np.ndarray) -> Hits:
    """Cast the rays through pixel coordinates ``xs`` [W] (columns) x ``ys`` [H] (rows).

    ``pose`` is the camera-to-world 4x4 of the camera (any rotation). Depths are camera z, metres.
    """
    C = np.asarray(pose, dtype=np.float64)[:3, 3].copy()
    rays = pixel_rays(pose, fx, fy, cx, cy, xs, ys)
    H, W = rays.shape[:2]
    origin = np.array([C[0], C[2]])
    band = max(_MIN_BAND_ROWS, -(-H // _MAX_BANDS))
    bands = [(r0, min(r0 + band, H)) for r0 in range(0, H, band)]
    candidates = _candidates(scene, origin, rays, C[1], bands)
    hy = rays[..., 1]
    with np.errstate(divide="ignore"):
        inv_y = 1.0 / np.where(np.abs(hy) < 1e-12, 1e-12, hy)                    # [H, W]
    best = np.full((H, W), np.inf)
    best_obj = np.full((H, W), -1, np.int64)
    best_face = np.full((H, W), -1, np.int8)
    num_all = np.einsum("nec,nec->ne", scene.normals, scene.corners - origin[None, None, :])  # [N, 4]
    for (r0, r1), obj in zip(bands, candidates):
        _hit_band(scene, C[1], rays, inv_y, num_all, slice(r0, r1), obj, best, best_obj, best_face)
    has = best_obj >= 0
    kind = np.where(has, scene.kind[np.maximum(best_obj, 0)], SKY).astype(np.int16)
    down = hy > 0
    z_ground = np.where(down, (scene.ground_y - C[1]) * inv_y, np.inf)
    on_ground = ~has & np.isfinite(z_ground)
    depth = np.where(has, best, z_ground)
    kind[on_ground] = GROUND
    return Hits(depth=depth, kind=kind, obj=best_obj, face=best_face, origin=C, rays=rays)
