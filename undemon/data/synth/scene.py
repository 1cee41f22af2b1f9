"""A random street scene: road layout, prisms (buildings, cars, trees, hedges, poles, signs, boxes), lighting.

Every solid is a vertical prism: a convex quadrilateral footprint in the (x, z) ground plane and
a vertical extent [y_top, y_bottom] (world y is down; the road is y = +1.65). Most streets of the
``train`` preset are residential, like KITTI's: one 2.7-3.3 m lane a direction, cars parked nose
to tail on both sides, detached houses (some with a roof step) behind front gardens with hedges
and big trees, street trees, street lights and sign posts. The others have 1-3 lanes a direction
(preset), 2.8-4.4 m wide, optional parking lanes and sidewalks of varied width, facades that
follow the street behind the sidewalks (split into pieces of at most 4 m along it so the
footprints stay convex and close to the curve) with gaps of 3-25 m, boxes and low walls on the
sidewalks, and obstacles (stopped cars, boxes, barrier walls) on the road wherever the camera's
path keeps clear of them, so they pass 2-40 m in front of and beside it. Cars, trees and street
lights are built in ``undemon.data.synth.props``. Materials are parameter rows that ``shade``
turns into textures; a row may name a photographic texture (``Scene.photos``). The sun's
shadows on the road are a map fixed in the world (``undemon.data.synth.shadow``).

Objects are placed in street coordinates, and a street that curves back on itself (a loop, or
the inside of a sharp bend, where a lateral offset beyond the radius folds over the centre line)
puts objects of one stretch onto the road of another. So, last, every object (a car with its
cabin and wheels, a tree with its crown) whose footprint comes within ``CLEARANCE_M`` of the camera's whole
planned path (``Trajectory.lane_u``/``lane_v``, the full street, so a longer drive on the same
street keeps the same scene) is dropped: no camera centre is ever closer than that to a solid.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import cv2
import numpy as np

from undemon.data.synth import bridges, props, traffic
from undemon.data.synth.kinds import (
    BOX,
    BUILDING,
    CABIN,
    CAR,
    CROWN,
    GROUND,
    HEDGE,
    N_PARAMS,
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
from undemon.data.synth.lanes import LANE_PARKING, LANE_SHARE, LANE_SIDEWALK_M, LANE_WIDTH_M, lane_frontage
from undemon.data.synth.path import StreetPath, Trajectory
from undemon.data.synth.presets import SynthSettings, get_preset
from undemon.data.synth.rig import CAMERA_HEIGHT_M
from undemon.data.synth.shadow import ShadowMap, make_shadow_map
from undemon.data.synth.street_parts import (
    RoadLayout,
    _Builder,
    _facade_params,
    _normals,
    _pick_named,
    _poles,
    _trees,
    footprint_distance,
)
from undemon.data.synth.traffic import Movers

__all__ = ["Scene", "RoadLayout", "Lighting", "StreetUV", "make_scene", "road_layout", "footprint_distance",
           "CLEARANCE_M", "BUILDING", "CAR", "CABIN", "POLE", "TRUNK", "CROWN", "BOX", "WALL", "WHEEL", "HEDGE",
           "SIGN", "ROOF", "GROUND", "SKY", "N_PARAMS", "PHOTO", "PHOTO_SIZE", "PHOTO_V", "PHOTO_MODE"]

CLEARANCE_M = 1.0  # least horizontal distance from the camera's path to any object's footprint
_CLOSE_SETBACK = (1.8, 3.5)  # m: front gardens of a close residential street (others: 1.5-7 m)
TERRACE_SHARE = 0.6              # of the sides of a ``terraced_rows`` preset's residential streets
TERRACE_SETBACK_M = (0.0, 0.3)   # a terraced row's facades: behind the sidewalk's outer edge
TERRACE_HEIGHT_M = (8.0, 17.0)   # three to five storeys
TERRACE_GAP = (0.1, (1.0, 4.0))  # (probability, metres): gateways and alleys between the houses
NARROW_SHARE = 0.5               # of the sides of a ``narrow_sides`` preset's residential streets
NARROW_SIDEWALK_M = (0.9, 1.6)   # a narrow side's sidewalk; the frontage starts at its outer edge
ROOM_M = 2.6                     # the room for poles, trees and boxes a sidewalk leaves (narrow sides: none)


@dataclass(frozen=True)
class Lighting:
    """Sun direction (unit, world, pointing to the sun), colours and exposure over time."""

    sun_dir: np.ndarray
    sun_rgb: np.ndarray
    ambient_rgb: np.ndarray
    sky_horizon: np.ndarray
    sky_zenith: np.ndarray
    cloudiness: float
    exposure_amp: float
    exposure_period_s: float
    exposure_phase: float
    jump_times: tuple[float, ...] = ()   # s: auto-exposure jumps (entering shade, sun, a tunnel mouth)
    jump_gains: tuple[float, ...] = ()   # gain after each jump
    jump_seconds: float = 0.2            # duration of each jump's ramp

    def exposure(self, t: np.ndarray | float) -> np.ndarray:
        """Global gain at times ``t`` (seconds): a slow oscillation around 1 times step-like jumps."""
        t = np.asarray(t, dtype=np.float64)
        gain = 1.0 + self.exposure_amp * np.sin(2 * np.pi * t / self.exposure_period_s + self.exposure_phase)
        level = np.ones_like(t)
        previous = 1.0
        for t0, g in zip(self.jump_times, self.jump_gains):
            a = np.clip((t - t0) / self.jump_seconds, 0.0, 1.0)
            level = level * (1.0 + (g / previous - 1.0) * a)
            previous = g
        return gain * level


@dataclass(frozen=True)
class StreetUV:
    """Street coordinates (u, v) on a regular ground grid, for bilinear look-up at world (x, z)."""

    x0: float
    z0: float
    res: float
    u: np.ndarray  # [nz, nx] float32
    v: np.ndarray  # [nz, nx] float32

    def lookup(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) at world (x, z) (same shapes); points off the grid get the nearest edge value."""
        nz, nx = self.u.shape
        fx = np.clip((x - self.x0) / self.res, 0, nx - 1.001)
        fz = np.clip((z - self.z0) / self.res, 0, nz - 1.001)
        ix, iz = fx.astype(np.int64), fz.astype(np.int64)
        wx, wz = (fx - ix).astype(np.float32), (fz - iz).astype(np.float32)

        def interp(g: np.ndarray) -> np.ndarray:
            a, b = g[iz, ix], g[iz, ix + 1]
            c, d = g[iz + 1, ix], g[iz + 1, ix + 1]
            return (a + (b - a) * wx) * (1 - wz) + (c + (d - c) * wx) * wz

        return interp(self.u), interp(self.v)


@dataclass(frozen=True)
class Scene:
    """Everything static about one sequence; arrays have one row per prism (N)."""

    street: StreetPath
    road: RoadLayout
    lighting: Lighting
    uv: StreetUV
    corners: np.ndarray      # [N, 4, 2] footprint (x, z), metres
    normals: np.ndarray      # [N, 4, 2] outward unit normal of edge corner[e] -> corner[e+1]
    y_top: np.ndarray        # [N] world y of the top face
    y_bottom: np.ndarray     # [N] world y of the bottom face (road: 1.65)
    kind: np.ndarray         # [N] int (BUILDING, CAR, ...)
    edge_a0: np.ndarray      # [N, 4] texture coordinate at the start of each edge, metres
    edge_alen: np.ndarray    # [N, 4] texture length of each edge, metres
    params: np.ndarray       # [N, N_PARAMS] float32 material parameters
    texture_seed: int
    ground_y: float = CAMERA_HEIGHT_M
    photos: tuple[str, ...] = ()  # names of the photographic textures (skimage.data) the params index
    shadow: ShadowMap | None = None  # sun shadows and contact darkening on the road (undemon.data.synth.shadow)
    movers: Movers | None = None  # the last rows move from frame to frame (undemon.data.synth.traffic)
    covers: tuple[tuple[float, float, float], ...] = ()  # bridges over the road: (u0, u1 metres, exposure gain)

    def at_frame(self, i: int) -> Scene:
        """The scene as frame ``i`` sees it: the movers placed for that frame (itself if none move)."""
        if self.movers is None or not len(self.movers.owner):
            return self
        corners = self.movers.corners_at(self.corners, i)
        return dataclasses.replace(self, corners=corners, normals=_normals(corners))

    @functools.cached_property
    def edge_table(self) -> np.ndarray:
        """[N * 4, 8] per (prism, edge), row 4 * prism + edge: start x, z, edge vector x, z,
        outward normal x, z, edge_a0, edge_alen (one gather per hit when shading)."""
        vec = np.roll(self.corners, -1, axis=1) - self.corners
        return np.concatenate([self.corners.reshape(-1, 2), vec.reshape(-1, 2), self.normals.reshape(-1, 2),
                               self.edge_a0.reshape(-1, 1), self.edge_alen.reshape(-1, 1)], axis=1)


def _pick_photo(rng: np.random.Generator, photos: int, probability: float) -> int:
    """A photographic texture index or -1; draws the same random numbers whether or not photos are on."""
    r, i = rng.random(), int(rng.integers(1 << 30))
    return i % photos if photos and r < probability else -1


def _buildings(b: _Builder, rng: np.random.Generator, side: float, curb: float, u_lo: float, u_hi: float,
               y_ground: float, cfg: SynthSettings | None = None, names: tuple[str, ...] = (), sidewalk: float = 3.0,
               residential: bool = False, close: bool = False, terraced: bool = False, room: float = ROOM_M) -> None:
    """Facades behind the sidewalk; on a residential street, detached houses behind front gardens
    (some with a roof step), 6-13 m high with gaps between them; ``close``: short front gardens
    (``_CLOSE_SETBACK``) and fewer, narrower gaps; ``terraced`` (a residential side): a row of
    houses 8-17 m high flush with the sidewalk's edge (``TERRACE_SETBACK_M``), with few narrow gaps.
    ``room``: the least width the frontage leaves from the curb (``ROOM_M``; 0 on a narrow side).
    ``names``: the scene's photos (``cfg.facade_photos`` of them may texture a facade)."""
    cfg = cfg or get_preset("train")
    u = u_lo
    min_setback = abs(curb) + max(sidewalk, room)  # leaves room for poles, trees and boxes on the sidewalk
    while u < u_hi:
        gap_p, gap = (0.45, (2.0, 9.0)) if residential else (cfg.gap_probability, cfg.gap_length)
        if residential and close:
            gap_p, gap = 0.3, (1.5, 5.0)
        if residential and terraced:
            gap_p, gap = TERRACE_GAP
        if rng.random() < gap_p:  # an alley, a drive or a gap between buildings
            u += rng.uniform(*gap)
            continue
        if residential and terraced:
            length, height = rng.uniform(6.0, 14.0), rng.uniform(*TERRACE_HEIGHT_M)
            setback = min_setback + rng.uniform(*TERRACE_SETBACK_M)
        elif residential:
            length, height = rng.uniform(8.0, 16.0), rng.uniform(6.0, 13.0)
            setback = min_setback + (rng.uniform(*_CLOSE_SETBACK) if close else rng.uniform(1.5, 7.0))
        else:
            length, height = rng.uniform(8.0, 30.0), rng.uniform(5.0, 25.0)
            setback = min_setback + rng.uniform(*cfg.setback_extra)
        depth = rng.uniform(8.0, 14.0)
        photo = _pick_named(rng, names, cfg.facade_photos, cfg.photo_probability)
        params = _facade_params(rng, u, photo)
        roof = residential and rng.random() < 0.7
        roof_h, roof_in = rng.uniform(1.5, 3.5), rng.uniform(1.2, 2.5)
        roof_colour = np.array([[0.45, 0.18, 0.12], [0.30, 0.30, 0.32], [0.55, 0.30, 0.20]][int(rng.integers(3))])
        roof_params = np.r_[roof_colour * rng.uniform(0.7, 1.2, 3), rng.uniform(0, 1000)]
        pieces = max(1, int(np.ceil(length / 4.0)))
        edges = np.linspace(u, u + length, pieces + 1)
        for a, c in zip(edges[:-1], edges[1:]):
            # Front edge first: texture coordinate along it is the street coordinate u.
            b.quad_street(a, c, side * setback, side * (setback + depth), y_ground - height, y_ground,
                          BUILDING, params, front_is_u=True)
            if roof:
                b.quad_street(a, c, side * (setback + roof_in), side * (setback + depth - roof_in),
                              y_ground - height - roof_h, y_ground - height + 0.01, ROOF, roof_params, joined=True)
        u += length


def _parked_cars(b: _Builder, rng: np.random.Generator, side: float, curb: float, u_lo: float, u_hi: float,
                 y_ground: float, dense: bool = False) -> None:
    """Cars parked nose to tail in the parking lane, 0.5-3 m apart, with longer gaps (drives)."""
    u = u_lo + rng.uniform(0.0, 6.0)
    empty, (g0, g1) = (0.1, (0.5, 2.0)) if dense else (0.25, (0.8, 3.0))
    while u < u_hi:
        if rng.random() < empty:
            u += rng.uniform(3.0, 10.0) if dense else rng.uniform(4.0, 15.0)
            continue
        width = 1.9  # the widest but vans: they stand up to 5 cm further out
        vc = side * (abs(curb) - 0.25 - width / 2 - rng.uniform(0.0, 0.25))
        heading = float(b.street.at(u + 2.4)[1]) + rng.normal(0.0, 0.02) + (np.pi if rng.random() < 0.5 else 0.0)
        centre = b.street.to_world(u + 2.5, vc)
        length = props.car(b, rng, centre, heading, y_ground)
        u += 2.5 + length / 2 + rng.uniform(g0, g1)


def _gardens(b: _Builder, rng: np.random.Generator, side: float, curb: float, u_lo: float, u_hi: float,
             y_ground: float, sidewalk: float, leaf: int = -1, close: bool = False, tall: bool = False,
             walls: np.random.Generator | None = None, photos: int = 0, room: float = ROOM_M) -> None:
    """Hedges along the sidewalk's outer edge and big trees in the front gardens behind them;
    ``close``: the trees every 4-12 m, 0.8-1.4 m behind the edge (in front of the facades);
    ``tall``: the hedges taller (``props.hedge``); ``walls``: the stream of ``_garden_wall``,
    which puts a low wall in front of half of the hedges (its draws leave ``rng``'s as they were);
    ``room``: as ``_buildings``'."""
    edge = abs(curb) + max(sidewalk, room)
    tree_v, tree_gap = ((0.8, 1.4), (4.0, 12.0)) if close else ((2.5, 5.0), (6.0, 22.0))
    u = u_lo + rng.uniform(0.0, 5.0)
    while u < u_hi:
        length = rng.uniform(4.0, 20.0)
        if rng.random() < 0.6:
            props.hedge(b, rng, u, u + length, side * (edge + 0.6), y_ground, leaf, tall)
            if walls is not None and walls.random() < GARDEN_WALL_SHARE:
                _garden_wall(b, walls, side, edge, u, u + length, y_ground, photos)
        u += length + rng.uniform(1.0, 8.0)
    u = u_lo + rng.uniform(0.0, 10.0)
    while u < u_hi:
        props.tree(b, rng, b.street.to_world(u, side * (edge + rng.uniform(*tree_v))), y_ground, big=True,
                   leaf_photo=leaf)
        u += rng.uniform(*tree_gap)


def _boxes(b: _Builder, rng: np.random.Generator, side: float, curb: float, u_lo: float, u_hi: float,
           y_ground: float) -> None:
    u = u_lo + rng.uniform(0.0, 8.0)
    while u < u_hi:  # boxes, bins, crates between the trees and the facades
        size = rng.uniform(0.5, 1.3)
        colour = rng.choice([[0.45, 0.32, 0.2], [0.15, 0.35, 0.2], [0.2, 0.25, 0.45], [0.5, 0.5, 0.48]])
        b.box_at(u, side * (abs(curb) + 1.6 + size / 2 + rng.uniform(0.0, 0.3)), size, size * rng.uniform(0.7, 1.0),
                 y_ground - size * rng.uniform(0.6, 1.1), y_ground, BOX,
                 np.array([*(np.array(colour) * rng.uniform(0.8, 1.2)), rng.uniform(0, 1000)]),
                 rng.normal(0.0, 0.1))
        u += rng.uniform(6.0, 20.0)


def _walls(b: _Builder, rng: np.random.Generator, side: float, curb: float, u_lo: float, u_hi: float,
           y_ground: float, photos: int, sidewalk: float) -> None:
    """Low walls and fences along the sidewalk's outer edge, some with a photographic poster texture."""
    u = u_lo + rng.uniform(0.0, 20.0)
    while u < u_hi:
        length, height = rng.uniform(2.0, 10.0), rng.uniform(0.6, 2.4)
        photo = _pick_photo(rng, photos, 0.6)
        colour = np.array([0.6, 0.58, 0.55]) * rng.uniform(0.6, 1.3, 3)
        b.box_at(u + length / 2, side * (abs(curb) + sidewalk - 0.3), length, rng.uniform(0.2, 0.4), y_ground - height,
                 y_ground, WALL, np.r_[np.clip(colour, 0.05, 0.95), rng.uniform(0, 1000), np.zeros(PHOTO - 4), photo,
                                       rng.uniform(1.5, 6.0)])
        u += length + rng.uniform(8.0, 40.0)


GARDEN_WALL_SHARE = 0.5           # of the hedges of a ``leafy_gardens`` street
GARDEN_WALL_HEIGHT_M = (0.4, 1.3)


def _garden_wall(b: _Builder, rng: np.random.Generator, side: float, edge: float, u0: float, u1: float,
                 y_ground: float, photos: int) -> None:
    """A low garden wall (stone, brick or render; some with a photographic texture) from street u0 to
    u1 at the sidewalk's outer edge ``edge`` (metres from the centre line), in front of a hedge;
    pieces of at most 3 m follow the street."""
    height, thick = rng.uniform(*GARDEN_WALL_HEIGHT_M), rng.uniform(0.2, 0.4)
    photo = _pick_photo(rng, photos, 0.6)
    colour = np.array([0.62, 0.58, 0.52]) * rng.uniform(0.5, 1.3, 3)
    params = np.r_[np.clip(colour, 0.05, 0.95), rng.uniform(0, 1000), np.zeros(PHOTO - 4), photo,
                   rng.uniform(1.0, 4.0)]
    edges = np.linspace(u0, u1, max(1, int(np.ceil((u1 - u0) / 3.0))) + 1)
    for j, (a, c) in enumerate(zip(edges[:-1], edges[1:])):
        b.quad_street(a, c, side * (edge - thick), side * edge, y_ground - height, y_ground, WALL, params,
                      joined=j > 0)


def _obstacles(b: _Builder, rng: np.random.Generator, road: RoadLayout, trajectory: Trajectory | None, u_lo: float,
               u_hi: float, y_ground: float, photos: int, cfg: SynthSettings) -> None:
    """Stopped cars, boxes and barrier walls on the road, 2.6 m or more beside the camera's path."""
    lanes = [-j * road.lane_width for j in range(2 * road.lanes)]
    u = max(u_lo, 8.0) + rng.uniform(*cfg.obstacle_spacing) * 0.3
    while u < u_hi:
        kind = rng.choice(["car", "box", "wall"], p=[0.45, 0.3, 0.25])
        length = {"car": rng.uniform(4.8, 5.2), "box": rng.uniform(0.6, 1.6), "wall": rng.uniform(1.5, 6.0)}[kind]
        width = {"car": rng.uniform(1.9, 2.0), "box": rng.uniform(0.6, 1.4), "wall": rng.uniform(0.3, 0.6)}[kind]
        us = np.linspace(u - length / 2 - 1.5, u + length / 2 + 1.5, 12)
        path = trajectory.lateral(us) if trajectory is not None else np.zeros_like(us)
        offsets = np.array(lanes) + rng.uniform(-0.3, 0.3)
        clear = [v for v in offsets if np.min(np.abs(path - v)) >= 1.9 + width / 2
                 and road.curb_left + width / 2 < v < road.curb_right - width / 2]
        if clear:
            vc = float(clear[int(rng.integers(len(clear)))])
            photo = _pick_photo(rng, photos, 0.5)
            if kind == "car":
                heading = float(b.street.at(u)[1]) + rng.normal(0.0, 0.05) + (np.pi if rng.random() < 0.5 else 0.0)
                props.car(b, rng, b.street.to_world(u, vc), heading, y_ground)
            else:
                height = rng.uniform(0.5, 1.4) if kind == "box" else rng.uniform(0.8, 2.5)
                colour = np.array([0.55, 0.45, 0.3]) * rng.uniform(0.5, 1.5, 3)
                b.box_at(u, vc, length, width, y_ground - height, y_ground, BOX if kind == "box" else WALL,
                         np.r_[np.clip(colour, 0.05, 0.95), rng.uniform(0, 1000), np.zeros(PHOTO - 4), photo,
                               rng.uniform(1.0, 4.0)], rng.normal(0.0, 0.15))
        u += rng.uniform(*cfg.obstacle_spacing)


def _lighting(rng: np.random.Generator) -> Lighting:
    elevation, azimuth = rng.uniform(np.deg2rad(15), np.deg2rad(60)), rng.uniform(0, 2 * np.pi)
    sun_dir = np.array([np.cos(elevation) * np.sin(azimuth), -np.sin(elevation), np.cos(elevation) * np.cos(azimuth)])
    overcast = rng.uniform(0.0, 1.0)
    warm = rng.uniform(-0.08, 0.08)
    sun = (1.0 - 0.6 * overcast) * rng.uniform(0.75, 0.95) * np.array([1.0 + warm, 1.0, 1.0 - warm])
    ambient = rng.uniform(0.35, 0.5) * np.array([0.95 - warm / 2, 1.0, 1.05 + warm / 2]) * (1 + 0.3 * overcast)
    zenith = np.array([0.25, 0.45, 0.85]) * (1 - overcast) + np.array([0.6, 0.62, 0.66]) * overcast
    horizon = np.array([0.75, 0.82, 0.92]) * (1 - overcast) + np.array([0.82, 0.83, 0.85]) * overcast
    return Lighting(sun_dir=sun_dir, sun_rgb=sun, ambient_rgb=ambient, sky_horizon=horizon, sky_zenith=zenith,
                    cloudiness=float(0.3 + 0.6 * overcast), exposure_amp=float(rng.uniform(0.04, 0.15)),
                    exposure_period_s=float(rng.uniform(6.0, 16.0)), exposure_phase=float(rng.uniform(0, 2 * np.pi)))


def _exposure_jumps(light: Lighting, rng: np.random.Generator, cfg: SynthSettings, duration: float = 600.0) -> Lighting:
    """``light`` with auto-exposure jumps every ``cfg.jump_seconds`` (first one after 0.5-3 s)."""
    times, gains = [], []
    t = rng.uniform(0.5, 3.0)
    while t < duration:
        times.append(float(t))
        gains.append(float(rng.uniform(*cfg.exposure_jumps)))
        t += rng.uniform(*cfg.jump_seconds)
    return dataclasses.replace(light, jump_times=tuple(times), jump_gains=tuple(gains),
                               jump_seconds=float(rng.uniform(0.1, 0.4)))


def road_layout(rng: np.random.Generator, cfg: SynthSettings,
                u_hi: float) -> tuple[RoadLayout, bool, bool, float, float]:
    """(layout, parking right, parking left, sidewalk right, sidewalk left) of a random street.

    A residential street (``cfg.residential_probability``) has one narrow lane a direction and
    parking on both sides (mostly), like KITTI's residential drives; a share of them
    (``cfg.close_frontage_probability``) has its houses and garden trees close to the sidewalk; a
    ``cfg.single_lanes`` preset draws ``LANE_SHARE`` of them as one-lane lanes (``synth.lanes``).
    """
    if cfg.street_type != "street":
        return _other_layout(rng, cfg, u_hi)
    residential = bool(rng.random() < cfg.residential_probability)
    lane_w = float(rng.uniform(*cfg.lane_width))
    lanes = int(rng.integers(cfg.lanes_per_side[0], cfg.lanes_per_side[1] + 1))
    park_right, park_left = bool(rng.random() < 0.7), bool(rng.random() < 0.5)
    if residential:
        lane_w = float(rng.uniform(*cfg.residential_lane_width))
        lanes = 1
        park_right, park_left = bool(rng.random() < 0.92), bool(rng.random() < 0.85)
    far_edge = -(2 * lanes - 0.5) * lane_w
    crossings = []
    u = rng.uniform(20.0, 80.0)
    while u < u_hi:
        crossings.append(float(u))
        u += rng.uniform(60.0, 160.0)
    lane_lines = tuple(-(j + 0.5) * lane_w for j in range(2 * lanes - 1) if j != lanes - 1)
    sidewalks = float(rng.uniform(*cfg.sidewalk)), float(rng.uniform(*cfg.sidewalk))
    if residential:
        sidewalks = float(rng.uniform(1.4, 2.6)), float(rng.uniform(1.4, 2.6))
    # Drawn last, and only by presets that build close streets: every other preset's streets stay as they were.
    close = residential and cfg.close_frontage_probability > 0 and bool(rng.random() < cfg.close_frontage_probability)
    narrow = (False, False)
    if residential and cfg.narrow_sides:  # drawn after everything else, as ``close``
        narrow = bool(rng.random() < NARROW_SHARE), bool(rng.random() < NARROW_SHARE)
        park_right, park_left = park_right and not narrow[0], park_left and not narrow[1]
        sidewalks = tuple(float(rng.uniform(*NARROW_SIDEWALK_M)) if n else w for n, w in zip(narrow, sidewalks))
    single = residential and cfg.single_lanes and bool(rng.random() < LANE_SHARE)  # drawn last, as ``close``
    if single:
        lane_w, narrow, crossings = float(rng.uniform(*LANE_WIDTH_M)), (True, True), []
        park_right, park_left = bool(rng.random() < LANE_PARKING), False
        sidewalks = float(rng.uniform(*LANE_SIDEWALK_M)), float(rng.uniform(*LANE_SIDEWALK_M))
        far_edge, lane_lines = -lane_w / 2, ()
    curb_right = lane_w / 2 + (2.3 if park_right else 0.4)
    curb_left = far_edge - (2.3 if park_left else 0.4)
    edges = () if single else (far_edge, *([lane_w / 2] if park_right else []))
    road = RoadLayout(curb_left=curb_left, curb_right=curb_right,
                      centre_line=None if single else -(lanes - 0.5) * lane_w, edge_lines=edges,
                      crossings=tuple(crossings), lane_width=lane_w, lanes=lanes, lane_lines=lane_lines,
                      residential=residential, close_frontage=close, narrow=narrow, single_lane=single)
    return road, park_right, park_left, sidewalks[0], sidewalks[1]


def _other_layout(rng: np.random.Generator, cfg: SynthSettings, u_hi: float) -> tuple[RoadLayout, bool, bool, float,
                                                                                      float]:
    """``road_layout`` of a city street or a country road (``cfg.street_type``)."""
    if cfg.street_type == "city":
        from undemon.data.synth.city import city_layout
        return city_layout(rng, cfg, u_hi)
    from undemon.data.synth.rural import rural_layout
    return rural_layout(rng, cfg, u_hi)


def _other_objects(b: _Builder, streams: list[np.random.Generator], road: RoadLayout, parking: tuple[bool, bool],
                   walks: tuple[float, float], cfg: SynthSettings, names: tuple[str, ...], u_lo: float, u_hi: float,
                   y_ground: float, leaf: int) -> None:
    """The static objects of a city street or a country road (streams 2-12 of ``make_scene``)."""
    if cfg.street_type == "city":
        from undemon.data.synth.city import build_city
        build_city(b, streams[2:13], road, parking, walks, cfg, names, u_lo, u_hi, y_ground, leaf)
    else:
        from undemon.data.synth.rural import build_road
        build_road(b, streams[2:13], road, u_lo, u_hi, y_ground, leaf)


def _movers(street: StreetPath, streams: list[np.random.Generator], road: RoadLayout, trajectory: Trajectory,
            cfg: SynthSettings, static: dict[str, np.ndarray], walks: tuple[float, float],
            y_ground: float) -> tuple[dict[str, np.ndarray] | None, Movers | None]:
    """The moving objects of a drive (``undemon.data.synth.traffic``): their arrays and motion, or (None, None)."""
    mb = _Builder(street)
    track = traffic.plan_traffic(mb, streams, street, road, trajectory, cfg,
                                 traffic.statics_on_road(static["corners"], static["kind"]), y_ground, walks)
    if not mb.rows:
        return None, None
    arrays = mb.arrays()
    owner = np.unique(np.asarray(mb.groups), return_inverse=True)[1].astype(np.int64)
    if owner.max() + 1 != len(track):
        raise ValueError("a mover lost its rows")
    return arrays, Movers(start=len(static["kind"]), owner=owner, base=track[:, 0].copy(), track=track[:, ::2].copy())


def _street_uv(street: StreetPath, margin: float = 60.0, res: float = 0.5) -> StreetUV:
    """Street coordinates on a ground grid via a labelled distance transform to the centre line."""
    step = max(1, int(round(0.5 / street.ds)))
    u_s, xz_s, h_s = street.u[::step], street.xz[::step], street.heading[::step]
    # Grid nodes on multiples of ``res``: the same world point gets the same value for any street length.
    x0 = np.floor((xz_s[:, 0].min() - margin) / res) * res
    z0 = np.floor((xz_s[:, 1].min() - margin) / res) * res
    nx = int(np.ceil((xz_s[:, 0].max() + margin - x0) / res)) + 1
    nz = int(np.ceil((xz_s[:, 1].max() + margin - z0) / res)) + 1
    ix = np.clip(np.round((xz_s[:, 0] - x0) / res).astype(np.int64), 0, nx - 1)
    iz = np.clip(np.round((xz_s[:, 1] - z0) / res).astype(np.int64), 0, nz - 1)
    grid = np.ones((nz, nx), np.uint8)
    grid[iz, ix] = 0
    _, labels = cv2.distanceTransformWithLabels(grid, cv2.DIST_L2, 5, labelType=cv2.DIST_LABEL_PIXEL)
    sample_of_label = np.zeros(int(labels.max()) + 1, np.int64)
    sample_of_label[labels[iz, ix]] = np.arange(len(u_s))
    k = sample_of_label[labels]
    gx = x0 + np.arange(nx)[None, :] * res
    gz = z0 + np.arange(nz)[:, None] * res
    dx, dz = gx - xz_s[k, 0], gz - xz_s[k, 1]
    h = h_s[k]
    u = u_s[k] + dx * np.sin(h) + dz * np.cos(h)
    v = dx * np.cos(h) - dz * np.sin(h)
    return StreetUV(x0=float(x0), z0=float(z0), res=res, u=u.astype(np.float32), v=v.astype(np.float32))


def _dressed_road(pick: np.random.Generator, road: RoadLayout, names: tuple[str, ...],
                  cfg: SynthSettings) -> tuple[RoadLayout, int]:
    """(``road`` with its asphalt and sidewalk photos and its asphalt colour, the leaf photo index),
    drawn from the ``pick`` stream (-1: no photo)."""
    road = dataclasses.replace(road, photo_road=_pick_named(pick, names, cfg.road_photos, 0.8),
                               photo_side=_pick_photo(pick, len(names), 0.6))
    leaf = _pick_named(pick, names, cfg.leaf_photos, 0.7)
    grey = pick.uniform(0.27, 0.48)
    road = dataclasses.replace(road, asphalt=tuple(float(c) for c in grey * pick.uniform(0.95, 1.05, 3)))
    return road, leaf


def _street_sides(b: _Builder, streams: list[np.random.Generator], road: RoadLayout, parking: tuple[bool, bool],
                  walks: tuple[float, float], cfg: SynthSettings, names: tuple[str, ...], u_lo: float, u_hi: float,
                  y_ground: float, leaf: int, garden_walls: list[np.random.Generator] | None = None,
                  terraced: tuple[bool, bool] = (False, False)) -> None:
    """The static objects along both sides of a town or residential street (streams 2-11, 14 and 15
    of ``make_scene``): buildings, parked cars or vehicles, poles, trees, then gardens or boxes and walls.
    ``garden_walls``: one stream a side for ``leafy_gardens`` (None: no garden walls); ``terraced``:
    (right, left), the residential sides built as terraced rows, which get a town street's boxes and
    low walls instead of gardens (on a narrow side some boxes stand partly inside the frontage). A
    one-lane lane's sides get ``lane_frontage`` and, on the right, parked cars only."""
    res = road.residential
    for j, (side, curb, parked, walk) in enumerate(((1.0, road.curb_right, parking[0], walks[0]),
                                                   (-1.0, road.curb_left, parking[1], walks[1]))):
        if road.single_lane:  # a lane: its frontage (streams 2 and 7), the parked cars
            lane_frontage(b, streams[2 + 5 * j], side, abs(curb) + walk, u_lo, u_hi, y_ground, leaf)
            if parked:
                _parked_cars(b, streams[3 + 5 * j], side, curb, u_lo, u_hi, y_ground, dense=True)
            continue
        row, room = res and terraced[j], 0.0 if road.narrow[j] else ROOM_M
        _buildings(b, streams[2 + 5 * j], side, curb, u_lo, u_hi, y_ground, cfg, names, walk, res,
                   road.close_frontage, row, room)
        if parked and cfg.large_share > 0:
            from undemon.data.synth.city import parked_vehicles
            parked_vehicles(b, streams[3 + 5 * j], side, curb, u_lo, u_hi, y_ground, cfg.large_share)
        elif parked:
            _parked_cars(b, streams[3 + 5 * j], side, curb, u_lo, u_hi, y_ground, dense=res)
        _poles(b, streams[4 + 5 * j], side, curb, u_lo, u_hi, y_ground)
        if not road.narrow[j]:  # no room for street trees on a narrow sidewalk
            _trees(b, streams[5 + 5 * j], side, curb, u_lo, u_hi, y_ground, dense=res, leaf=leaf)
        if res and not row:
            tall = cfg.leafy_gardens or (cfg.tall_hedges and road.close_frontage)
            _gardens(b, streams[6 + 5 * j], side, curb, u_lo, u_hi, y_ground, walk, leaf, road.close_frontage,
                     tall, garden_walls[j] if garden_walls else None, len(names), room)
        else:
            _boxes(b, streams[6 + 5 * j], side, curb, u_lo, u_hi, y_ground)
            _walls(b, streams[14 + j], side, curb, u_lo, u_hi, y_ground, len(names), walk)


def make_scene(rng: np.random.Generator, street: StreetPath, u_hi: float, texture_seed: int,
               settings: SynthSettings | str = "train", trajectory: Trajectory | None = None,
               photos: bool = True, layout: tuple | None = None) -> Scene:
    """Populate ``street`` with buildings, street furniture and road obstacles from u = -40 m to ``u_hi``.

    Each kind of object on each side draws from its own random stream, so a longer street
    (larger ``u_hi``) only adds objects at its far end. ``layout``: the ``road_layout`` result
    (drawn here from the first stream if None). ``photos``: use the preset's photographic
    textures (needs scikit-image). ``trajectory``: the camera's drive; road obstacles keep clear
    of its path, and every object within ``CLEARANCE_M`` of that path is dropped.
    """
    cfg = get_preset(settings)
    streams = [np.random.default_rng(int(x)) for x in rng.integers(0, 2 ** 63 - 1, size=16)]
    y_ground = CAMERA_HEIGHT_M
    road, park_right, park_left, walk_right, walk_left = layout or road_layout(streams[0], cfg, u_hi)
    names = cfg.photo_textures if photos else ()
    pick = streams[13]
    road, leaf = _dressed_road(pick, road, names, cfg)
    u_lo = max(float(street.u[0]) + 5.0, -40.0)
    u_hi = min(u_hi, float(street.u[-1]) - 5.0)
    b = _Builder(street)
    extra = [np.random.default_rng(int(x)) for x in rng.integers(0, 2 ** 63 - 1, size=8)]  # new elements only
    parking, walks = (park_right, park_left), (walk_right, walk_left)
    if cfg.street_type != "street":
        _other_objects(b, streams, road, parking, walks, cfg, names, u_lo, u_hi, y_ground, leaf)
    else:
        garden_walls = ([np.random.default_rng(int(x)) for x in extra[7].integers(0, 2 ** 63 - 1, size=2)]
                        if cfg.leafy_gardens else None)
        terraced = ((bool(extra[7].random() < TERRACE_SHARE), bool(extra[7].random() < TERRACE_SHARE))
                    if cfg.terraced_rows else (False, False))  # drawn after the walls' streams: they stay
        _street_sides(b, streams, road, parking, walks, cfg, names, u_lo, u_hi, y_ground, leaf, garden_walls,
                      terraced)
    _obstacles(b, streams[12], road, trajectory, u_lo, u_hi, y_ground, len(names), cfg)
    covers = ()
    if cfg.bridge_probability > 0 and extra[0].random() < cfg.bridge_probability:
        covers = bridges.add_bridges(b, extra[1], road, u_lo, u_hi, y_ground)
    if trajectory is not None:  # last, so that no random number moves: see the module docstring
        b.drop_near(street.to_world(trajectory.lane_u, trajectory.lane_v), CLEARANCE_M)
    light = _exposure_jumps(_lighting(streams[1]), pick, cfg)
    arrays = b.arrays()
    uv = _street_uv(street)
    shadow = make_shadow_map(street, uv, arrays["corners"], arrays["y_top"], arrays["y_bottom"], arrays["kind"],
                             light.sun_dir, y_ground)
    movers = None
    if trajectory is not None and (cfg.traffic > 0 or cfg.lead_probability > 0 or cfg.people > 0):
        moving, movers = _movers(street, extra[2:7], road, trajectory, cfg, arrays, walks, y_ground)
        if moving is not None:
            arrays = {k: np.concatenate([arrays[k], moving[k]]) for k in arrays}
    return Scene(street=street, road=road, lighting=light, uv=uv, texture_seed=texture_seed, ground_y=y_ground,
                 photos=tuple(names), shadow=shadow, movers=movers, covers=covers, **arrays)
