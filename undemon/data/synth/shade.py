"""Materials and lighting: procedural textures evaluated at the hit points (numpy).

Textures are functions of surface coordinates in metres (world x, z on the road and on top
faces; along-edge and height on vertical faces), so every view of a point sees the same albedo.
Lighting is Lambertian (sun + ambient) and view independent, which keeps stereo and temporal
views photo-consistent; only the global exposure changes over time. The sky depends on the ray
direction only (it is at infinity). Materials may use a photographic texture
(``undemon.data.synth.photo``, scikit-image's bundled images) in place of or on top of the
procedural patterns: facades, boxes, walls, the asphalt and the sidewalks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from undemon.data.synth import materials, street_kit
from undemon.data.synth import photo as photo_tex
from undemon.data.synth.kinds import (
    BOX,
    BUILDING,
    CABIN,
    CAR,
    CROWN,
    GROUND,
    HEDGE,
    PHOTO,
    PHOTO_MODE,
    PHOTO_SIZE,
    PHOTO_V,
    POLE,
    ROOF,
    SIGN,
    SKY,
    TRUNK,
    WALL,
    WHEEL,
)
from undemon.data.synth.noise import fbm, hash2, pulse_coverage, value_noise
from undemon.data.synth.scene import RoadLayout, Scene
from undemon.data.synth.trace import Hits

__all__ = ["shade"]

_F32 = np.float32


_box_coverage, _mix, _fade = materials.box_coverage, materials.mix, materials.fade


def _photo(scene: Scene, ids: np.ndarray, a: np.ndarray, b: np.ndarray, fp: np.ndarray,
           size: np.ndarray | float, detail: np.ndarray | bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(colour [n, 3], used [n] bool) of the photographic textures ``ids`` (-1 = none) at (a, b) metres.

    Where ``detail`` is set, the colour is the photo's luminance over its mean (grey, mean 1): a
    detail pattern to multiply a material's own colour with.
    """
    ids = np.asarray(ids).astype(np.int64)
    out = np.zeros((ids.size, 3), _F32)
    used = ids >= 0
    size = np.broadcast_to(np.asarray(size, np.float64), ids.shape)
    detail = np.broadcast_to(np.asarray(detail, bool), ids.shape)
    for t in np.unique(ids[used]):
        m = ids == t
        photo = photo_tex.load(scene.photos[int(t)])
        col = photo_tex.sample(photo, a[m], b[m], fp[m], size[m])
        lum = col.mean(axis=1, keepdims=True) / max(float(photo.mean.mean()), 1e-3)
        out[m] = np.where(detail[m][:, None], lum, col)
    return out, used


def _facade(a, b, fa, fb, p, front, height, seed, scene: Scene | None = None) -> np.ndarray:
    """Facade albedo at (a along, b up) metres; ``fa``, ``fb``: pixel footprint along a and b."""
    base = p[:, 0:3]
    fiso = np.maximum(fa, fb)
    an = a + p[:, 10]  # per-building offset: facades facing each other do not share their noise
    grain = fbm(an, b, seed + 1, 0.5, 5, fiso, gain=0.7)
    # Horizontal plaster strokes / courses: long along the facade, fine vertically, so they stay
    # visible (and unaliased) when the facade is seen at a grazing angle.
    courses = fbm(an * 0.06, b, seed + 2, 1.0, 4, np.maximum(fa * 0.06, fb), gain=0.75)
    stains = fbm(an * 0.5, b * 0.15, seed + 3, 0.5, 2, fiso)  # weathering streaks running down the wall
    albedo = base * ((0.35 + 1.3 * grain) * (0.55 + 0.9 * courses) * (0.75 + 0.5 * stains))[:, None]
    if scene is not None and scene.photos and np.any(p[:, PHOTO] >= 0):
        mode = p[:, PHOTO_MODE] > 0.5
        tex, used = _photo(scene, p[:, PHOTO], an, b + p[:, PHOTO_V], fiso, p[:, PHOTO_SIZE], mode)
        tinted = tex * np.where(mode[:, None], base, 0.5 + base) * (0.75 + 0.5 * stains)[:, None]
        albedo = np.where(used[:, None], tinted, albedo)
    bricks = (p[:, 7] > 0.5) & (p[:, PHOTO] < 0)
    if np.any(bricks):
        row = np.floor(b / 0.075)
        a_off = a + 0.125 * (row % 2)
        mortar = 1 - (1 - pulse_coverage(b, 0.075, 0.0, 0.012, fb)) * (1 - pulse_coverage(a_off, 0.25, 0.0, 0.012, fa))
        tone = 0.85 + 0.3 * hash2(np.floor(a_off / 0.25), row, seed + 5) * _fade(fiso, 0.075)
        brick = albedo * tone[:, None]
        brick = _mix(brick, np.array([0.75, 0.73, 0.68], _F32) * (0.8 + 0.4 * grain[:, None]), mortar)
        albedo = np.where(bricks[:, None], brick, albedo)
    floor_h, spacing, win_w, win_h, origin, ground_floor = p[:, 3], p[:, 4], p[:, 5], p[:, 6], p[:, 8], p[:, 9]
    rel = a - origin
    wh = win_h * floor_h
    sill = (floor_h - wh) * 0.55
    upper = (b > ground_floor) & (b < height - 1.0)
    cv = pulse_coverage(b, floor_h, ground_floor + sill, wh, fb) * upper
    ch = pulse_coverage(rel, spacing, spacing * (1 - win_w) / 2, spacing * win_w, fa)
    frame_v = pulse_coverage(b, floor_h, ground_floor + sill - 0.08, wh + 0.16, fb) * upper
    frame_h = pulse_coverage(rel, spacing, spacing * (1 - win_w) / 2 - 0.08, spacing * win_w + 0.16, fa)
    shop_v = _box_coverage(b, 0.5, ground_floor - 0.7, fb)
    shop_h = pulse_coverage(rel, 2 * spacing, 0.3 * spacing, 1.4 * spacing, fa)
    ledges = pulse_coverage(b, floor_h, ground_floor - 0.1, 0.14, fb) * (b < height - 0.8)  # floor ledges
    glass_cells = hash2(np.floor(rel / spacing), np.floor((b - ground_floor) / floor_h), seed + 9)
    glass = (np.array([0.10, 0.13, 0.18], _F32) * (1 - p[:, 11:12]) + np.array([0.16, 0.13, 0.10], _F32) * p[:, 11:12])
    glass = glass * (0.6 + 1.4 * glass_cells)[:, None]
    window = np.clip(cv * ch, 0, 1) * front
    frame = np.clip(frame_v * frame_h - cv * ch, 0, 1) * front
    shop = np.clip(shop_v * shop_h, 0, 1) * front
    albedo = _mix(albedo, base * 0.7, ledges * front)
    albedo = _mix(albedo, np.array([0.82, 0.80, 0.76], _F32), frame)
    glass_w = np.maximum(window, shop)
    on = np.flatnonzero(glass_w > 0)
    if on.size:  # reflections on the glass
        glass[on] *= (0.4 + 1.2 * fbm(an[on], b[on], seed + 11, 1.0, 3, fiso[on], gain=0.7))[:, None]
    albedo = _mix(albedo, glass, glass_w)
    cornice = _box_coverage(b, height - 0.6, height, fb)
    plinth = _box_coverage(b, -1.0, 0.45, fb)
    albedo = _mix(albedo, base * 0.55, np.maximum(cornice, plinth))
    return albedo


def _street_footprints(u: np.ndarray, fp_long: np.ndarray, fp_lat: np.ndarray, view_heading: np.ndarray,
                       scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(fp_u, fp_v) float32 [n]: the pixel footprint (metres) projected on the street's u and v axes."""
    street_heading = scene.street.at(u)[1]
    phi = view_heading - street_heading
    c, s = np.abs(np.cos(phi)), np.abs(np.sin(phi))
    fp_u = np.sqrt((fp_long * c) ** 2 + (fp_lat * s) ** 2).astype(_F32)
    fp_v = np.sqrt((fp_long * s) ** 2 + (fp_lat * c) ** 2).astype(_F32)
    return fp_u, fp_v


def _asphalt(x: np.ndarray, z: np.ndarray, u: np.ndarray, v: np.ndarray, fp_u: np.ndarray, fp_v: np.ndarray,
             fp_n: np.ndarray, grain: np.ndarray, scene: Scene, seed: int) -> np.ndarray:
    """[n, 3] asphalt albedo before paint: grain, streaks along u, aggregate, patches, tyre tracks, photo."""
    road = scene.road
    # Longitudinal streaks (tyre polish, rolled aggregate): long along u, fine across v.
    streaks = fbm(u * 0.05, v, seed + 45, 1.0, 5, np.maximum(fp_u * 0.05, fp_v), gain=0.75)
    speckle = fbm(x, z, seed + 44, 6.0, 3, fp_n, gain=0.8)  # aggregate, visible close to the camera
    asphalt = np.array(scene.road.asphalt, _F32) * (np.maximum(0.1 + 1.7 * grain, 0.1) * (0.3 + 1.4 * streaks)
                                                    * (0.4 + 1.2 * speckle))[:, None]
    patches = value_noise(x * 0.12, z * 0.12, seed + 43)
    lane = road.lane_width
    v_lane = np.mod(v + lane / 2, lane) - lane / 2      # offset from the nearest lane centre
    tracks = 1.0 - 0.08 * _box_coverage(np.abs(v_lane), 0.45, 1.05, fp_v)  # darker tyre tracks in every lane
    asphalt = asphalt * ((0.75 + 0.5 * patches) * tracks)[:, None]
    if road.photo_road >= 0 and scene.photos:
        tex, _ = _photo(scene, np.full(u.shape, road.photo_road), x, z, fp_n, 2.5)
        lum = tex.mean(axis=1)
        asphalt = asphalt * (0.75 + 0.5 * lum / max(float(np.mean(lum)), 1e-3) * 0.5)[:, None]
    return asphalt


def _paint_coverage(u: np.ndarray, v: np.ndarray, fp_u: np.ndarray, fp_v: np.ndarray,
                    road: RoadLayout) -> np.ndarray:
    """[n] coverage in [0, 1] of the road markings: centre, edge and lane lines, zebra crossings."""
    paint = np.zeros(v.shape, _F32)
    if road.centre_line is not None:
        paint = _box_coverage(v, road.centre_line - 0.06, road.centre_line + 0.06, fp_v) * pulse_coverage(
            u, 9.0, 0.0, 3.0, fp_u)
    for line in road.edge_lines:
        paint = np.maximum(paint, _box_coverage(v, line - 0.075, line + 0.075, fp_v))
    for line in road.lane_lines:
        paint = np.maximum(paint, _box_coverage(v, line - 0.06, line + 0.06, fp_v) * pulse_coverage(
            u, 12.0, 4.0, 3.0, fp_u))
    for u0 in road.crossings:
        zebra = _box_coverage(u, u0, u0 + 4.0, fp_u) * pulse_coverage(v, 1.0, 0.0, 0.5, fp_v)
        paint = np.maximum(paint, zebra * _box_coverage(v, road.curb_left + 0.5, road.curb_right - 0.3, fp_v))
    return paint


def _with_sidewalks(albedo: np.ndarray, x: np.ndarray, z: np.ndarray, u: np.ndarray, v: np.ndarray,
                    fp_u: np.ndarray, fp_v: np.ndarray, fp_n: np.ndarray, grain: np.ndarray, scene: Scene,
                    seed: int) -> np.ndarray:
    """[n, 3] the road ``albedo`` with curbs and sidewalks (or a rural verge) outside [curb_left, curb_right]."""
    road = scene.road
    # Paving tiles with dark joints.
    tile = 0.6
    joints = 1 - (1 - pulse_coverage(u, tile, 0.0, 0.02, fp_u)) * (1 - pulse_coverage(v, tile, 0.0, 0.02, fp_v))
    tone = 0.85 + 0.3 * hash2(np.floor(u / tile), np.floor(v / tile), seed + 49) * _fade(fp_n, tile)
    pavement = np.array([0.62, 0.60, 0.56], _F32) * (tone * (0.4 + 1.2 * grain))[:, None]
    pavement = _mix(pavement, pavement * 0.5, joints)
    if road.photo_side >= 0 and scene.photos:
        tex, _ = _photo(scene, np.full(u.shape, road.photo_side), u, v, fp_n, 3.0, True)
        pavement = pavement * np.clip(0.3 + 0.7 * tex, 0.2, 2.0)
    kerb = np.array([0.70, 0.70, 0.68], _F32) * (0.85 + 0.3 * grain)[:, None]
    w_right = _box_coverage(v, road.curb_right, 1e6, fp_v)
    w_left = _box_coverage(v, -1e6, road.curb_left, fp_v)
    k_right = _box_coverage(v, road.curb_right, road.curb_right + 0.22, fp_v)
    k_left = _box_coverage(v, road.curb_left - 0.22, road.curb_left, fp_v)
    side = np.clip(w_right + w_left, 0, 1)
    kerbs = np.clip(k_right + k_left, 0, 1)
    if road.rural:  # no kerbs: the shoulder, the verge and the fields
        pavement = kerb = street_kit.verge(u, v, x, z, fp_n, road, seed)
    out = _mix(albedo, pavement, side)
    return _mix(out, kerb, kerbs)


def _road(x, z, fp_long, fp_lat, view_heading, scene: Scene, seed) -> np.ndarray:
    """Road / sidewalk albedo at world (x, z).

    ``fp_long``, ``fp_lat``: pixel footprint along and across the view direction (metres);
    ``view_heading``: heading of the view ray (rad). Patterns in street coordinates (u, v) are
    filtered with the footprint projected on the u and v axes.
    """
    u, v = scene.uv.lookup(x, z)
    fp_u, fp_v = _street_footprints(u, fp_long, fp_lat, view_heading, scene)
    fp_n = np.maximum(fp_long, fp_lat)
    grain = fbm(x, z, seed + 41, 0.3, 7, fp_n, gain=0.72)
    asphalt = _asphalt(x, z, u, v, fp_u, fp_v, fp_n, grain, scene, seed)
    paint = _paint_coverage(u, v, fp_u, fp_v, scene.road)
    wear = 0.6 + 0.5 * grain
    albedo = _mix(asphalt, np.array([0.85, 0.85, 0.82], _F32) * wear[:, None], paint)
    return _with_sidewalks(albedo, x, z, u, v, fp_u, fp_v, fp_n, grain, scene, seed)


def _sky(ray: np.ndarray, pix: float, scene: Scene, seed: int) -> np.ndarray:
    d = ray / np.linalg.norm(ray, axis=-1, keepdims=True)
    up = np.clip(-d[:, 1], 0.0, 1.0)
    light = scene.lighting
    t = (1 - np.exp(-4.0 * up)).astype(_F32)[:, None]
    rgb = light.sky_horizon.astype(_F32) + (light.sky_zenith - light.sky_horizon).astype(_F32) * t
    denom = up + 0.08
    cx, cz = d[:, 0] / denom, d[:, 2] / denom
    fp = pix / denom ** 2
    clouds = fbm(cx * 3.0, cz * 3.0, seed + 61, 0.6, 6, fp * 3.0)
    cover = np.clip((clouds - (0.75 - 0.4 * light.cloudiness)) * 4.0, 0, 1) * np.clip(up * 8, 0, 1)
    rgb = _mix(rgb, np.array([0.92, 0.92, 0.93], _F32) * (0.75 + 0.3 * clouds)[:, None], cover)
    glow = np.clip(d @ light.sun_dir, 0, 1) ** 24
    return rgb + (light.sun_rgb.astype(_F32) * 0.35)[None, :] * glow[:, None].astype(_F32)


@dataclass(frozen=True)
class _SolidHits:
    """Prism hits in surface coordinates, one entry a pixel (arrays [n], ``params`` [n, N_PARAMS]).

    ``along``, ``height``: texture coordinates in metres (along the edge and above the road on
    side faces, world x and z on top and bottom faces); ``local``: distance along the edge from
    its first corner (world x on tops); ``edge_len``: the edge's length; ``fp``, ``fp_a``,
    ``fp_b``: pixel footprint (isotropic, along ``along``, along ``height``), metres;
    ``nx``, ``ny``, ``nz``: the face normal.
    """

    kind: np.ndarray
    obj: np.ndarray
    face: np.ndarray
    side: np.ndarray
    params: np.ndarray
    along: np.ndarray
    local: np.ndarray
    height: np.ndarray
    edge_len: np.ndarray
    fp: np.ndarray
    fp_a: np.ndarray
    fp_b: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    nz: np.ndarray

    def part(self, sl: slice) -> _SolidHits:
        """The hits of the slice ``sl`` (views)."""
        return _SolidHits(**{f.name: getattr(self, f.name)[sl] for f in fields(self)})

    def top_height(self, scene: Scene) -> np.ndarray:
        """[n] float32 height of each hit prism's top above the road, metres."""
        return (scene.ground_y - scene.y_top[self.obj]).astype(_F32)


def _solid_hits(scene: Scene, hits: Hits, idx: np.ndarray, fx_: float, fy_: float) -> _SolidHits:
    """The prism hits at flat pixel indices ``idx`` in surface coordinates, with their footprints."""
    pix = max(1.0 / fx_, 1.0 / fy_)
    obj = hits.obj.ravel()[idx]
    face = hits.face.ravel()[idx]
    ray = hits.ray(idx)
    depth = hits.depth.ravel()[idx]
    px = hits.origin[0] + depth * ray[:, 0]
    pz = hits.origin[2] + depth * ray[:, 2]
    side = face < 4
    row = scene.edge_table[obj * 4 + np.where(side, face, 0)]
    frac = ((px - row[:, 0]) * row[:, 2] + (pz - row[:, 1]) * row[:, 3]) / (row[:, 2] ** 2 + row[:, 3] ** 2)
    alen = row[:, 7]
    # Surface coordinates: (along the edge, height above the road) on sides, world (x, z) on tops.
    along = np.where(side, row[:, 6] + frac * alen, px).astype(_F32)
    local = np.where(side, frac * np.abs(alen), px).astype(_F32)
    height = np.where(side, scene.ground_y - (hits.origin[1] + depth * ray[:, 1]), pz).astype(_F32)
    alen = np.abs(alen).astype(_F32)
    ray = ray.astype(_F32)
    depth32 = depth.astype(_F32)
    nx = np.where(side, row[:, 4], 0.0).astype(_F32)
    nz = np.where(side, row[:, 5], 0.0).astype(_F32)
    ny = np.where(side, _F32(0.0), np.where(face == 4, _F32(-1.0), _F32(1.0)))
    ray_h = np.hypot(ray[:, 0], ray[:, 2])
    dot_h = np.abs(nx * ray[:, 0] + nz * ray[:, 2])
    cos = (dot_h + np.abs(ny * ray[:, 1])) / np.sqrt(ray_h * ray_h + ray[:, 1] * ray[:, 1])
    fp = depth32 * _F32(pix) / np.maximum(cos, _F32(0.05))
    # Pixel footprint on vertical faces: along the edge (foreshortened) and vertically.
    fp_a = np.where(side, depth32 * ray_h / (_F32(fx_) * np.maximum(dot_h / ray_h, _F32(0.05))), fp)
    fp_b = np.where(side, depth32 / _F32(fy_), fp)
    return _SolidHits(kind=scene.kind[obj], obj=obj, face=face, side=side, params=scene.params[obj], along=along,
                      local=local, height=height, edge_len=alen, fp=fp, fp_a=fp_a, fp_b=fp_b, nx=nx, ny=ny, nz=nz)


def _building_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] facade (front faces) and wall albedo of building hits."""
    return _facade(h.along, h.height, h.fp_a, h.fp_b, h.params, (h.face == 0).astype(_F32), h.top_height(scene),
                   seed + 100, scene)


def _car_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] painted car body albedo."""
    return materials.car_body(h.local, h.height, h.fp, h.params, h.edge_len, h.side, h.face, h.top_height(scene),
                              seed + 200)


def _cabin_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] car glass house albedo."""
    return materials.car_glass(h.local, h.height, h.fp, h.params, h.edge_len, h.side, seed + 200)


def _wheel_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] axle block (tyre and rim) albedo."""
    return materials.wheel(h.local, h.height, h.fp, h.params, h.edge_len, h.side, seed + 200)


def _foliage_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] leaves of a tree crown or a hedge, with a leafy photo's detail where the material names one."""
    a, b, f, q = h.along, h.height, h.fp, h.params
    tex = None
    if scene.photos and np.any(q[:, PHOTO] >= 0):
        lum, used = _photo(scene, q[:, PHOTO], a + q[:, 3], b + q[:, PHOTO_V], f, q[:, PHOTO_SIZE], True)
        tex = np.where(used, lum[:, 0], 1.0)
    return materials.foliage(a, b, f, q, seed + (321 if h.kind[0] == CROWN else 331), tex)


def _sign_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] sign plate albedo."""
    return materials.sign(h.local, h.height, h.fp, h.params, h.edge_len, h.side, h.top_height(scene), seed)


def _roof_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] roof tile albedo."""
    return materials.roof(h.along, h.height, h.fp, h.params, seed)


def _pole_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] pole albedo: painted metal, darker at its foot."""
    b, f, q = h.height, h.fp, h.params
    g = fbm((h.local + q[:, 3]) * 4, b, seed + 301, 0.5, 5, f)
    alb = q[:, 0:3] * (0.75 + 0.5 * g)[:, None]
    return _mix(alb, alb * 0.5, _box_coverage(b, -1, 0.35, f) * h.side)


def _trunk_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] tree bark albedo."""
    q = h.params
    g = fbm((h.local + q[:, 3]) * 3, h.height * 0.5, seed + 311, 1.0, 6, h.fp)
    return q[:, 0:3] * (0.5 + 1.0 * g)[:, None]


def _kit_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] albedo of street furniture of ``street_kit.KIT_KINDS`` (one class)."""
    return street_kit.kit_albedo(int(h.kind[0]), h.local, h.along, h.height, h.fp, h.params, h.edge_len, h.side,
                                 h.top_height(scene), seed)


def _box_or_wall_albedo(scene: Scene, h: _SolidHits, seed: int) -> np.ndarray:
    """[n, 3] planked box or jointed wall albedo (one class), under a photo where the material names one."""
    a, b, f, q, sd = h.along, h.height, h.fp, h.params, h.side
    g = fbm(h.local + q[:, 3], b, seed + 331, 1.0, 6, f)
    if h.kind[0] == BOX:
        planks = pulse_coverage(b, 0.15, 0.0, 0.015, f) * sd
        alb = _mix(q[:, 0:3] * (0.7 + 0.6 * g)[:, None], q[:, 0:3] * 0.4, planks)
    else:  # concrete / plaster wall with joints every 2 m
        joints = pulse_coverage(h.local, 2.0, 0.0, 0.02, f) * sd
        alb = _mix(q[:, 0:3] * (0.45 + 1.1 * g)[:, None], q[:, 0:3] * 0.5, joints)
    if scene.photos:
        mode = q[:, PHOTO_MODE] > 0.5
        tex, used = _photo(scene, q[:, PHOTO], a + q[:, 3], b + q[:, PHOTO_V], f, q[:, PHOTO_SIZE], mode)
        tex = np.where(mode[:, None], tex * q[:, 0:3], tex)
        alb = np.where(used[:, None], tex * (0.85 + 0.3 * g)[:, None], alb)
    return alb


#: the albedo of each object class: (scene, the hits of that one class, texture seed) -> [n, 3] float32
_ALBEDO_OF_KIND: dict[int, Callable[[Scene, _SolidHits, int], np.ndarray]] = {
    BUILDING: _building_albedo, CAR: _car_albedo, CABIN: _cabin_albedo, WHEEL: _wheel_albedo,
    CROWN: _foliage_albedo, HEDGE: _foliage_albedo, SIGN: _sign_albedo, ROOF: _roof_albedo, POLE: _pole_albedo,
    TRUNK: _trunk_albedo, **{kind: _kit_albedo for kind in street_kit.KIT_KINDS},
    BOX: _box_or_wall_albedo, WALL: _box_or_wall_albedo,
}


def _solid_light(scene: Scene, h: _SolidHits) -> np.ndarray:
    """[n, 3] float32 light on the hits: ambient (darker at the foot of side faces) + Lambertian sun."""
    light = scene.lighting
    sun = light.sun_dir.astype(_F32)
    lambert = np.clip(h.nx * sun[0] + h.ny * sun[1] + h.nz * sun[2], 0.0, 1.0)
    leafy = np.isin(h.kind, (CROWN, HEDGE))  # foliage scatters: softer than a flat face's Lambertian light
    lambert = np.where(leafy, 0.3 + 0.55 * lambert, lambert).astype(_F32)
    ao = np.where(h.side, 1.0 - 0.35 * np.exp(-np.maximum(h.height, 0.0) / _F32(0.6)), _F32(1.0))
    return (light.ambient_rgb.astype(_F32)[None, :] * ao[:, None]
            + light.sun_rgb.astype(_F32)[None, :] * lambert[:, None])


def _solids(scene: Scene, hits: Hits, idx: np.ndarray, fx_: float,
            fy_: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pixel indices, albedo [n, 3], lighting [n, 3]) of the prism hits at flat pixel indices ``idx``.

    The indices come back sorted by object class so that each class is one contiguous slice.
    """
    kind_all = scene.kind[hits.obj.ravel()[idx]]
    order = np.argsort(kind_all, kind="stable")
    idx, k = idx[order], kind_all[order]
    solid = _solid_hits(scene, hits, idx, fx_, fy_)
    albedo = np.zeros((len(idx), 3), _F32)
    classes = np.unique(k)
    starts = np.searchsorted(k, classes, side="left")
    ends = np.searchsorted(k, classes, side="right")
    for cls, i0, i1 in zip(classes, starts, ends):
        albedo_of = _ALBEDO_OF_KIND.get(int(cls))
        if albedo_of is not None:
            albedo[i0:i1] = albedo_of(scene, solid.part(slice(i0, i1)), scene.texture_seed)
    return idx, albedo, _solid_light(scene, solid)


def shade(scene: Scene, hits: Hits, fx: float, fy: float) -> tuple[np.ndarray, np.ndarray]:
    """(linear RGB [H, W, 3] float32 before exposure, albedo grey level [H, W] float32 in [0, 1])."""
    H, W = hits.depth.shape
    rgb = np.zeros((H * W, 3), _F32)
    grey = np.zeros(H * W, _F32)
    pix = max(1.0 / fx, 1.0 / fy)
    light = scene.lighting
    kind = hits.kind.ravel()

    idx = np.flatnonzero(kind == SKY)
    if idx.size:
        rgb[idx] = _sky(hits.ray(idx), pix, scene, scene.texture_seed)

    idx = np.flatnonzero(kind == GROUND)
    if idx.size:
        ray = hits.ray(idx)
        depth = hits.depth.ravel()[idx]
        x = (hits.origin[0] + depth * ray[:, 0]).astype(_F32)
        z = (hits.origin[2] + depth * ray[:, 2]).astype(_F32)
        norm = np.linalg.norm(ray, axis=1)
        cos = np.abs(ray[:, 1]) / norm
        fp_lat = (depth * np.hypot(ray[:, 0], ray[:, 2]) / fx).astype(_F32)   # across the view, metres
        fp_long = (depth * norm / (fy * np.maximum(cos, 1e-3))).astype(_F32)   # along the view (foreshortened)
        heading = np.arctan2(ray[:, 0], ray[:, 2])
        albedo = _road(x, z, fp_long, fp_lat, heading, scene, scene.texture_seed)
        sun = light.sun_rgb * max(0.0, -float(light.sun_dir[1]))
        if scene.shadow is not None:
            sunlit, sky = scene.shadow.lookup(*scene.uv.lookup(x, z))
            lit = (light.ambient_rgb.astype(_F32)[None, :] * sky[:, None]
                   + sun.astype(_F32)[None, :] * sunlit[:, None])
        else:
            lit = (light.ambient_rgb + sun).astype(_F32)[None, :]
        rgb[idx] = albedo * lit
        grey[idx] = albedo.mean(axis=1)

    idx = np.flatnonzero(kind > 0)
    if idx.size:
        idx, albedo, lit = _solids(scene, hits, idx, fx, fy)
        rgb[idx] = albedo * lit
        grey[idx] = albedo.mean(axis=1)
    return rgb.reshape(H, W, 3), np.clip(grey, 0.0, 1.0).reshape(H, W)
