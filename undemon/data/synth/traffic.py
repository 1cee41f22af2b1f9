"""Moving traffic: cars, vans, trucks, buses, cyclists and pedestrians that move during a drive.

A mover is one object (the prisms of ``props.car``, ``vehicles.large_vehicle``,
``people.pedestrian`` or ``people.cyclist``) built at its position in frame 0 and moved rigidly
in the ground plane for every later frame (``Movers.corners_at``); its heights never change. The
movers of a scene are the last rows of its arrays, and ``Scene.at_frame(i)`` is the scene with
them placed for frame ``i``: depth, images and scans stay exact for every frame. They break the
static-scene assumption of a temporal loss, as KITTI's traffic does; the presets keep them to a
moderate share of the pixels (the sun casts no shadow of a mover on the road).

- The lead car: in the camera's lane (it follows the camera's own planned path, lane changes
  included) with its rear 5-40 m ahead of the camera (a smooth random gap, new targets every
  2-6 s); it never reverses.
- Lane traffic: vehicles at a constant speed a lane (4-14 m/s, scaled to the preset's top speed)
  in the camera's other lanes (overtaking it, or being overtaken, right beside it) and in the
  oncoming lanes, ``cfg.traffic`` per 100 m of lane, some of them large (``cfg.large_share``).
- Cyclists ride at the right curb in the camera's direction, pedestrians walk (or stand) on
  both sidewalks (``cfg.people``).

A mover is dropped if, at any frame or half frame, it comes within 0.5 m of the camera's car
(4.5 x 1.8 m around the camera), or its footprint meets a parked car, a road obstacle or a mover
kept before it. Movers are placed up to 150 m beyond the drive's last camera position, so a
longer drive on the same street can have more of them (and drop one that meets the camera later).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from undemon.data.synth import people, props, vehicles
from undemon.data.synth.kinds import BOX, CAR, WALL

__all__ = ["Movers", "plan_traffic", "lead_track", "overlaps", "EGO_BOX"]

EGO_BOX = (-3.0, 1.5, 0.9)  # the camera's car: metres behind and ahead of the camera, half width
_MARGIN = 0.5               # metres between a mover and the camera's car at any time
_HEADWAY = 8.0              # least metres between two vehicles of a lane


@dataclass(frozen=True)
class Movers:
    """The scene rows from ``start`` on move: row ``start + k`` belongs to mover ``owner[k]``, built at
    ``base[m]`` = (x, z, heading) and at ``track[m, i]`` = (x, z, heading) in frame ``i`` (metres, rad)."""

    start: int
    owner: np.ndarray
    base: np.ndarray
    track: np.ndarray

    def corners_at(self, corners: np.ndarray, i: int) -> np.ndarray:
        """[N, 4, 2] footprints of every row in frame ``i`` (the static rows unchanged)."""
        out = np.array(corners, dtype=np.float64)
        i = min(max(int(i), 0), self.track.shape[1] - 1)
        base, now = self.base[self.owner], self.track[self.owner, i]
        d = now[:, 2] - base[:, 2]
        c, s = np.cos(d)[:, None], np.sin(d)[:, None]
        rel = out[self.start:] - base[:, None, :2]
        out[self.start:, :, 0] = rel[..., 0] * c + rel[..., 1] * s + now[:, None, 0]
        out[self.start:, :, 1] = -rel[..., 0] * s + rel[..., 1] * c + now[:, None, 1]
        return out


def _street_track(street, u: np.ndarray, lateral=None, v: float = 0.0, oncoming: bool = False) -> np.ndarray:
    """[S, 3] (x, z, heading) along street coordinates ``u`` [S] at ``lateral(u)`` (a callable) or the
    fixed offset ``v`` (metres); the heading follows the path (turned by pi for ``oncoming``)."""
    def at(uu: np.ndarray) -> np.ndarray:
        return street.to_world(uu, lateral(uu) if lateral is not None else np.full_like(uu, v))

    d = at(u + 0.5) - at(u - 0.5)
    heading = np.arctan2(d[:, 0], d[:, 1]) + (np.pi if oncoming else 0.0)
    return np.concatenate([at(u), heading[:, None]], axis=1)


def lead_track(rng: np.random.Generator, cam_u: np.ndarray, times: np.ndarray, length: float) -> np.ndarray:
    """[S] arc length of the lead car's centre at ``times`` [S] s: its rear 5-40 m ahead of the camera
    at ``cam_u`` [S] m (a smooth random gap, new targets every 2-6 s), never moving backwards."""
    knot_t, knot_g = [0.0], [rng.uniform(5.0, 40.0)]
    while knot_t[-1] < 600.0:  # a fixed horizon: a longer drive has the same gaps at the same times
        knot_t.append(knot_t[-1] + rng.uniform(2.0, 6.0))
        knot_g.append(rng.uniform(5.0, 40.0))
    k = np.clip(np.searchsorted(knot_t, times, side="right") - 1, 0, len(knot_t) - 2)
    t0, t1 = np.asarray(knot_t)[k], np.asarray(knot_t)[k + 1]
    a = 0.5 - 0.5 * np.cos(np.pi * np.clip((times - t0) / (t1 - t0), 0.0, 1.0))
    gap = np.asarray(knot_g)[k] * (1 - a) + np.asarray(knot_g)[k + 1] * a
    return np.maximum.accumulate(cam_u + gap + length / 2)


def overlaps(track: np.ndarray, length: float, width: float, others: np.ndarray, margin: float = 0.2) -> bool:
    """Whether the box ``length`` x ``width`` (metres) at ``track`` [S, 3] (x, z, heading) meets any
    footprint ``others`` [S, K, 4, 2] (at the same times) or [K, 4, 2] (fixed), grown by ``margin``.

    The test separates along the box's own two axes only: it may report a touch that a full test
    would not (never the reverse), which only drops a mover more."""
    if others.size == 0:
        return False
    f = np.stack([np.sin(track[:, 2]), np.cos(track[:, 2])], axis=1)        # [S, 2]
    r = np.stack([np.cos(track[:, 2]), -np.sin(track[:, 2])], axis=1)
    rel = (others if others.ndim == 4 else others[None]) - track[:, None, None, :2]
    a = np.einsum("skcd,sd->skc", rel, f)
    c = np.einsum("skcd,sd->skc", rel, r)
    along = (a.min(axis=2) < length / 2 + margin) & (a.max(axis=2) > -length / 2 - margin)
    across = (c.min(axis=2) < width / 2 + margin) & (c.max(axis=2) > -width / 2 - margin)
    return bool(np.any(along & across))


def _box_corners(track: np.ndarray, length: float, width: float, back: float | None = None) -> np.ndarray:
    """[S, 4, 2] footprint of a box at ``track`` [S, 3]: from ``back`` (default -length/2) to back + length."""
    lo = -length / 2 if back is None else back
    f = np.stack([np.sin(track[:, 2]), np.cos(track[:, 2])], axis=1)
    r = np.stack([np.cos(track[:, 2]), -np.sin(track[:, 2])], axis=1)
    pts = [(lo, -width / 2), (lo + length, -width / 2), (lo + length, width / 2), (lo, width / 2)]
    return np.stack([track[:, :2] + f * a + r * c for a, c in pts], axis=1)


@dataclass
class _Plan:
    """The drive as the planner samples it: times and the camera's car at each frame and half frame."""

    street: object
    times: np.ndarray    # [S] s
    cam_u: np.ndarray    # [S] m
    ego: np.ndarray      # [S, 4, 2] footprint of the camera's car
    statics: np.ndarray  # [K, 4, 2] parked cars and road obstacles
    kept: list           # [S, 4, 2] footprints of the movers kept so far
    y_ground: float


def _sampled(trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times [S], camera arc length [S], camera (x, z, yaw) [S, 3]) at every frame and half frame."""
    t = trajectory.times
    s = np.arange(2 * len(t) - 1) * 0.5
    times = np.interp(s, np.arange(len(t)), t)
    u = np.interp(s, np.arange(len(t)), trajectory.u)
    poses = trajectory.poses
    yaw = np.unwrap(np.arctan2(poses[:, 0, 2], poses[:, 2, 2]))
    cam = np.stack([np.interp(s, np.arange(len(t)), poses[:, 0, 3]), np.interp(s, np.arange(len(t)), poses[:, 2, 3]),
                    np.interp(s, np.arange(len(t)), yaw)], axis=1)
    return times, u, cam


def _build(mb, rng: np.random.Generator, what: str, at: np.ndarray, y_ground: float) -> tuple[float, float]:
    """Add the object ``what`` (car, large, van, box_truck, pedestrian, cyclist) at ``at`` (x, z, heading)."""
    centre, h = np.array(at[:2]), float(at[2])
    if what == "pedestrian":
        return people.pedestrian(mb, rng, centre, h, y_ground)
    if what == "cyclist":
        return people.cyclist(mb, rng, centre, h, y_ground)
    if what == "car":
        return props.car(mb, rng, centre, h, y_ground), 2.0
    return vehicles.large_vehicle(mb, rng, centre, h, y_ground, None if what == "large" else what)


def _try_add(mb, plan: _Plan, rng: np.random.Generator, track: np.ndarray, what: str, kept_tracks: list) -> None:
    """Build one mover at ``track[0]`` (frame 0) and keep it if it stays clear of everything."""
    start = len(mb.rows)
    length, width = _build(mb, rng, what, track[0], plan.y_ground)
    clear = (not overlaps(track, length, width, plan.ego[:, None], _MARGIN)
             and not overlaps(track, length, width, plan.statics)
             and not any(overlaps(track, length, width, k[:, None]) for k in plan.kept))
    if not clear:
        del mb.rows[start:], mb.groups[start:]
        return
    plan.kept.append(_box_corners(track, length, width))
    kept_tracks.append(track)


def _lane_movers(mb, plan: _Plan, rng: np.random.Generator, v: float, oncoming: bool, cfg, u_end: float,
                 kept: list) -> None:
    """Vehicles at one constant speed in the lane at lateral ``v`` (metres), ``cfg.traffic`` per 100 m."""
    speed = rng.uniform(4.0, 14.0) * min(1.0, cfg.max_speed / 20.0)
    travel = speed * float(plan.times[-1])
    u = -60.0 + rng.exponential(100.0 / cfg.traffic)
    hi = u_end + (travel if oncoming else 0.0)
    while u < hi:
        what = "large" if rng.random() < cfg.large_share * 0.6 else "car"
        us = u + (-speed if oncoming else speed) * plan.times
        ok = (us > float(plan.street.u[0]) + 5.0) & (us < float(plan.street.u[-1]) - 5.0)
        if ok.all():
            _try_add(mb, plan, rng, _street_track(plan.street, us, v=v, oncoming=oncoming), what, kept)
        u += _HEADWAY + 12.0 + rng.exponential(100.0 / cfg.traffic)


def _people(mb, plan: _Plan, rng: np.random.Generator, road, cfg, walks: tuple[float, float], u_end: float,
            kept: list) -> None:
    """Pedestrians on both sidewalks (``cfg.people`` per 10 m) and cyclists at the right curb."""
    for side, curb, walk in ((1.0, road.curb_right, walks[0]), (-1.0, road.curb_left, walks[1])):
        u = -30.0 + rng.exponential(10.0 / cfg.people)
        while u < u_end:
            speed = 0.0 if rng.random() < 0.3 else rng.uniform(0.8, 1.6) * (1 if rng.random() < 0.5 else -1)
            v = side * (abs(curb) + min(max(1.8, 0.6 * walk), max(walk, 2.6) - 0.5))
            us = u + speed * plan.times
            _try_add(mb, plan, rng, _street_track(plan.street, us, v=v, oncoming=speed < 0), "pedestrian", kept)
            u += 1.0 + rng.exponential(10.0 / cfg.people)
    u = -30.0 + rng.exponential(50.0 / cfg.people)
    while u < u_end:
        speed = rng.uniform(3.0, 6.5)
        us = u + speed * plan.times
        _try_add(mb, plan, rng, _street_track(plan.street, us, v=road.curb_right - 0.7), "cyclist", kept)
        u += 6.0 + rng.exponential(50.0 / cfg.people)


def plan_traffic(mb, streams: list[np.random.Generator], street, road, trajectory, cfg, statics: np.ndarray,
                 y_ground: float, walks: tuple[float, float] = (3.0, 3.0)) -> np.ndarray:
    """Add the drive's movers to the builder ``mb`` (empty, one group a mover); returns their tracks
    [movers, S, 3] (x, z, heading) at every frame and half frame. ``statics``: [K, 4, 2] footprints the
    movers must not meet; ``walks``: sidewalk widths right and left (metres)."""
    times, cam_u, cam = _sampled(trajectory)
    ego = _box_corners(cam, EGO_BOX[1] - EGO_BOX[0], 2 * EGO_BOX[2], back=EGO_BOX[0])
    plan = _Plan(street=street, times=times, cam_u=cam_u, ego=ego, statics=statics, kept=[], y_ground=y_ground)
    kept: list[np.ndarray] = []
    u_end = float(cam_u[-1]) + 150.0
    if streams[0].random() < cfg.lead_probability:
        r, p = streams[0].random(), cfg.large_share * 2 / 3  # a van or a box truck (<= 9.6 m) leads in p of them
        what = "van" if r < p / 2 else "box_truck" if r < p else "car"
        lu = lead_track(streams[0], cam_u, times, 4.8 if what == "car" else 10.0)
        if lu[-1] < float(street.u[-1]) - 10.0:
            _try_add(mb, plan, streams[0], _street_track(street, lu, lateral=trajectory.lateral), what, kept)
    if cfg.traffic > 0:
        for j in range(1, 2 * road.lanes):
            _lane_movers(mb, plan, streams[j % 3 + 1], -j * road.lane_width, j >= road.lanes, cfg, u_end, kept)
    if cfg.people > 0:
        _people(mb, plan, streams[4], road, cfg, walks, u_end, kept)
    return np.stack(kept) if kept else np.zeros((0, len(times), 3))


def statics_on_road(corners: np.ndarray, kind: np.ndarray) -> np.ndarray:
    """[K, 4, 2] the footprints of ``corners`` [N, 4, 2] that movers must not cross (cars, boxes, walls)."""
    return corners[np.isin(kind, (CAR, BOX, WALL))]
