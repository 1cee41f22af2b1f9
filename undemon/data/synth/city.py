"""City streets (the ``city`` presets): several lanes, shop fronts, traffic lights, pedestrians.

The road has 2-3 lanes a direction (3.0-3.5 m) with parking on some sides and zebra crossings
every 60-160 m. Shop fronts stand 0-0.6 m behind the sidewalk's outer edge, 10-30 m high and
6-25 m long with few gaps (their facades have windows floor by floor and a taller ground floor),
four in ten with an awning (kind ``AWNING``, 2.7-3.1 m up, 1.0-1.8 m deep, striped). Each crossing
has a traffic light on each side (a pole, an arm of 3-6 m over the road with a signal head at
5.2-5.8 m, a second head on the pole at 2.4-3.0 m; kind ``SIGNAL`` for the heads). Street lights,
sign posts and a few trees stand near the curb; parked vehicles are a mix of cars, vans, box
trucks, buses and trailers (``cfg.large_share``). Pedestrians and cyclists are movers
(``undemon.data.synth.traffic``).
"""

from __future__ import annotations

import numpy as np

from undemon.data.synth import props, vehicles
from undemon.data.synth.kinds import AWNING, BUILDING, POLE, SIGNAL
from undemon.data.synth.presets import SynthSettings
from undemon.data.synth.street_parts import RoadLayout, _facade_params, _pick_named, _poles, _trees

__all__ = ["city_layout", "build_city", "parked_vehicles", "traffic_light"]


def city_layout(rng: np.random.Generator, cfg: SynthSettings, u_hi: float) -> tuple[RoadLayout, bool, bool, float,
                                                                                      float]:
    """(layout, parking right, parking left, sidewalk right, sidewalk left) of a city street, metres."""
    lane_w = float(rng.uniform(*cfg.lane_width))
    lanes = int(rng.integers(cfg.lanes_per_side[0], cfg.lanes_per_side[1] + 1))
    park_right, park_left = bool(rng.random() < 0.5), bool(rng.random() < 0.4)
    curb_right = lane_w / 2 + (2.3 if park_right else 0.4)
    far_edge = -(2 * lanes - 0.5) * lane_w
    curb_left = far_edge - (2.3 if park_left else 0.4)
    crossings, u = [], rng.uniform(20.0, 70.0)
    while u < u_hi:
        crossings.append(float(u))
        u += rng.uniform(60.0, 160.0)
    edges = [far_edge] + ([lane_w / 2] if park_right else [])
    lane_lines = tuple(-(j + 0.5) * lane_w for j in range(2 * lanes - 1) if j != lanes - 1)
    road = RoadLayout(curb_left=curb_left, curb_right=curb_right, centre_line=-(lanes - 0.5) * lane_w,
                      edge_lines=tuple(edges), crossings=tuple(crossings), lane_width=lane_w, lanes=lanes,
                      lane_lines=lane_lines)
    return road, park_right, park_left, float(rng.uniform(*cfg.sidewalk)), float(rng.uniform(*cfg.sidewalk))


def _awning(b, rng: np.random.Generator, u0: float, u1: float, side: float, front: float, y_ground: float) -> None:
    """A striped awning over the sidewalk from ``u0`` to ``u1`` in front of a facade at |v| = ``front``."""
    depth, low = rng.uniform(1.0, 1.8), rng.uniform(2.7, 3.1)
    colour = np.array([[0.6, 0.1, 0.1], [0.1, 0.35, 0.2], [0.15, 0.2, 0.5], [0.8, 0.6, 0.1]][int(rng.integers(4))])
    params = np.array([*colour * rng.uniform(0.8, 1.1), rng.uniform(0, 1000), rng.uniform(0.3, 0.6)])
    edges = np.linspace(u0, u1, max(1, int(np.ceil((u1 - u0) / 4.0))) + 1)
    for j, (a, c) in enumerate(zip(edges[:-1], edges[1:])):
        b.quad_street(a, c, side * (front - depth), side * front, y_ground - low - 0.25, y_ground - low, AWNING,
                      params, front_is_u=True, joined=j > 0)


def _shop_fronts(b, rng: np.random.Generator, side: float, curb: float, walk: float, u_lo: float, u_hi: float,
                 y_ground: float, cfg: SynthSettings, names: tuple[str, ...]) -> None:
    """Tall facades close behind the sidewalk, some with an awning over it."""
    front = abs(curb) + max(walk, 2.6)
    u = u_lo
    while u < u_hi:
        if rng.random() < cfg.gap_probability:
            u += rng.uniform(*cfg.gap_length)
            continue
        length, height = rng.uniform(6.0, 25.0), rng.uniform(10.0, 30.0)
        setback = front + rng.uniform(*cfg.setback_extra)
        params = _facade_params(rng, u, _pick_named(rng, names, cfg.facade_photos, cfg.photo_probability))
        params[9] = rng.uniform(3.8, 4.8)  # a tall ground floor (the shops)
        edges = np.linspace(u, u + length, max(1, int(np.ceil(length / 4.0))) + 1)
        for a, c in zip(edges[:-1], edges[1:]):
            b.quad_street(a, c, side * setback, side * (setback + rng.uniform(10.0, 14.0)), y_ground - height,
                          y_ground, BUILDING, params, front_is_u=True)
        if rng.random() < 0.4:
            _awning(b, rng, u + 0.3, u + length - 0.3, side, setback, y_ground)
        u += length


def traffic_light(b, rng: np.random.Generator, centre: np.ndarray, heading: float, towards_road: np.ndarray,
                  reach: float, y_ground: float) -> None:
    """A pole at ``centre`` (x, z) with a signal head on it and one at the end of an arm of ``reach`` m."""
    shade = rng.uniform(0.2, 0.5)
    metal = np.array([shade, shade, shade * 1.05, rng.uniform(0, 1000)])
    height = rng.uniform(5.2, 5.8)
    b.box_world(centre, heading, 0.18, 0.18, y_ground - height - 0.3, y_ground, POLE, metal)
    b.box_world(centre + towards_road * reach / 2, heading + np.pi / 2, reach, 0.12, y_ground - height - 0.3,
                y_ground - height - 0.15, POLE, metal, joined=True)
    lit = float(rng.integers(3))  # the lamp that is on: 0 red, 1 amber, 2 green
    head = np.array([0.08, 0.08, 0.08, rng.uniform(0, 1000), lit])
    b.box_world(centre + towards_road * reach, heading, 0.3, 0.35, y_ground - height - 0.15,
                y_ground - height + 0.85, SIGNAL, head, joined=True)
    low = rng.uniform(2.4, 3.0)
    b.box_world(centre + towards_road * 0.3, heading, 0.3, 0.35, y_ground - low - 1.0, y_ground - low, SIGNAL, head,
                joined=True)


def _traffic_lights(b, rng: np.random.Generator, road: RoadLayout, u_lo: float, u_hi: float, y_ground: float) -> None:
    """A traffic light on each side of every zebra crossing (before it for the camera's direction)."""
    for u0 in road.crossings:
        for side, curb, u in ((1.0, road.curb_right, u0 - 1.5), (-1.0, road.curb_left, u0 + 5.5)):
            if not u_lo < u < u_hi:
                continue
            centre = b.street.to_world(u, side * (abs(curb) + 0.5))
            inward = b.street.to_world(u, side * (abs(curb) - 0.5)) - centre
            reach = min(rng.uniform(3.0, 6.0), road.lane_width * road.lanes)
            traffic_light(b, rng, centre, float(b.street.at(u)[1]), inward / np.linalg.norm(inward), reach, y_ground)


def parked_vehicles(b, rng: np.random.Generator, side: float, curb: float, u_lo: float, u_hi: float, y_ground: float,
                    large_share: float) -> None:
    """Cars nose to tail in the parking lane with vans, trucks, buses, trailers (``large_share`` of them)."""
    u = u_lo + rng.uniform(0.0, 6.0)
    while u < u_hi:
        if rng.random() < 0.2:
            u += rng.uniform(4.0, 15.0)
            continue
        heading = float(b.street.at(u + 2.5)[1]) + rng.normal(0.0, 0.02) + (np.pi if rng.random() < 0.5 else 0.0)
        if rng.random() < large_share:
            length, width = vehicles.large_vehicle(b, rng, b.street.to_world(u + 7.0, side * (abs(curb) - 1.45)),
                                                   heading, y_ground)
            u += 7.0 + length / 2 + rng.uniform(0.8, 3.0)
            continue
        length = props.car(b, rng, b.street.to_world(u + 2.5, side * (abs(curb) - 0.25 - 0.95 - rng.uniform(0, 0.2))),
                           heading, y_ground)
        u += 2.5 + length / 2 + rng.uniform(0.8, 3.0)


def build_city(b, streams: list[np.random.Generator], road: RoadLayout, parking: tuple[bool, bool],
               walks: tuple[float, float], cfg: SynthSettings, names: tuple[str, ...], u_lo: float, u_hi: float,
               y_ground: float, leaf: int) -> None:
    """The static objects of a city street (every kind on each side from its own stream)."""
    for j, (side, curb) in enumerate(((1.0, road.curb_right), (-1.0, road.curb_left))):
        _shop_fronts(b, streams[5 * j], side, curb, walks[j], u_lo, u_hi, y_ground, cfg, names)
        if parking[j]:
            parked_vehicles(b, streams[5 * j + 1], side, curb, u_lo, u_hi, y_ground, cfg.large_share)
        _poles(b, streams[5 * j + 2], side, curb, u_lo, u_hi, y_ground)
        _trees(b, streams[5 * j + 3], side, curb, u_lo, u_hi, y_ground, leaf=leaf)
    _traffic_lights(b, streams[10], road, u_lo, u_hi, y_ground)
