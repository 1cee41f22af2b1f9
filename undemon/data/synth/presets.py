"""Named distributions of synthetic drives (``undemon-synth --preset``) and their random streams.

``train`` (the default) is the training distribution: speeds 0-20 m/s (0-2 m a frame at 10 Hz)
with stops and starts (about 10% of the frames stand still) and a new target speed every 1-4 s, curves down to a 15 m
radius (both
signs), lane changes, bumps that pitch and roll the camera (up to ~1.5 and ~1 degrees), exposure
jumps, streets of 1-2 lanes a direction with varied sidewalks and setbacks, gaps between
buildings, obstacles (cars, boxes, walls) on the road 2-40 m ahead, and photographic textures
(scikit-image's bundled brick, grass, gravel, coffee, chelsea, astronaut, camera) beside the
procedural ones: facades from brick, gravel and grass (cropped, scaled and tinted per facade),
the asphalt's grain from gravel, leaves from grass. Three streets in four are residential (one
narrow lane a direction, parking on both sides, gardens, hedges and trees).

``heldout`` is the same distribution drawn from other random streams: a drive of any seed and
index under ``heldout`` shares no random numbers with any ``train`` drive. ``heldout-wide`` is
outside the training range (never use it for training): mostly fast, 14-26 m/s targets (up to
2.6 m a frame) with rarer stops,
wider streets (2-3 lanes a direction, farther facades), sharper curves (12 m radius), stronger
bumps and exposure changes, no residential streets, and photographic textures that ``train``
never uses (rocket, coins, moon, immunohistochemistry, page; procedural leaves).

``train-close`` and ``heldout-close`` are ``train`` and ``heldout`` with half of the residential
streets built closer: houses 1.8-3.5 m behind the sidewalk's outer edge instead of 1.5-7 m, fewer
and narrower gaps between them, and big garden trees every 4-12 m between the hedges and the
facades, so that houses and foliage fill more of the view above the parked cars, as on many of
KITTI's residential streets. They draw on the same random streams as ``train`` and ``heldout``:
drive i of ``train-close`` is drive i of ``train`` (the same street, drive, cars and light), with
only the frontage of a close street changed; a drive whose street is not close is the same drive,
pixel for pixel.

``train-tall`` and ``heldout-tall`` are ``train-close`` and ``heldout-close`` whose close streets
have tall hedges: 1.6-3.6 m high instead of 0.7-1.9 m, so that they rise above the camera (1.65 m)
into the view above the horizon, as the hedges and walls of foliage along many of KITTI's
residential streets do. Every random number is drawn as in the close presets (a hedge's height is
the same draw, mapped to the taller range): drive i is the close preset's drive i with only the
hedges of a close street raised.

``train-leafy`` and ``heldout-leafy`` are ``train-tall`` and ``heldout-tall`` with gardens like
those of many of KITTI's residential streets in every residential street, close or not: every
hedge 1.6-3.6 m high, and half of them behind a low garden wall (0.4-1.3 m of stone, brick or
render) at the sidewalk's outer edge. The walls draw from a stream of their own: drive i is the
tall preset's drive i with only the hedges and walls of a residential street changed; a drive
whose street is not residential is the same drive, pixel for pixel.

``city``, ``road`` and ``traffic`` add the street types of KITTI's raw drives that the presets
above do not draw (``undemon.data.synth.city``, ``undemon.data.synth.rural``,
``undemon.data.synth.traffic``): ``city`` has 2-3 lanes a direction, shop fronts 0-0.6 m behind
the sidewalk (10-30 m high, with windows and awnings), traffic lights at the crossings, street
lights, pedestrians and cyclists, moving traffic and parked vans, trucks and buses; ``road``
runs through open fields (a far horizon), woods and tree lines, with guard rails, fences,
utility poles and traffic; ``traffic`` is ``train``'s streets with moving cars (one 5-40 m ahead
in the camera's lane in most drives, others oncoming and in the other lanes) and parked vans,
box trucks, buses and trailers. City and road drives pass under bridges and underpasses (their
shadows, and the auto exposure opening under them). ``kitti-mix`` draws each drive as one type,
as KITTI's raw drives are distributed (approximately: city 30%, residential 40%, road 20%,
campus and other 10%). Each has a held-out twin (``heldout-city``, ``heldout-road``,
``heldout-traffic``, ``heldout-kitti-mix``) with its own random streams, disjoint from every
training preset's for every seed. Their new random numbers come from streams of their own, so
the presets above draw exactly what they drew before.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SynthSettings", "PRESETS", "DEFAULT_PRESET", "get_preset", "DRIVE_TYPES", "MIX_SHARES", "drive_type",
           "drive_settings", "STREET_TYPES"]

STREET_TYPES = ("street", "city", "road")  # what make_scene builds (street: the residential / town street)


@dataclass(frozen=True)
class SynthSettings:
    """Ranges of one preset (metres, seconds, m/s; ``stream`` salts the random streams)."""

    name: str
    stream: int
    max_speed: float = 20.0            # m/s
    max_accel: float = 5.0             # m/s^2
    max_lateral_accel: float = 6.0     # m/s^2: speed is capped to sqrt(a / curvature) in curves
    stop_probability: float = 0.15     # per speed knot
    cruise_speed: tuple[float, float] = (0.5, 20.0)  # m/s, range of the target speeds that are not stops
    knot_seconds: tuple[float, float] = (1.0, 4.0)
    max_curvature: float = 1.0 / 15.0  # 1/m
    lane_change_probability: float = 0.5   # per 60 m of street
    lane_width: tuple[float, float] = (2.8, 3.8)
    lanes_per_side: tuple[int, int] = (1, 2)
    sidewalk: tuple[float, float] = (1.5, 5.0)
    setback_extra: tuple[float, float] = (0.0, 8.0)   # facade behind the sidewalk's outer edge
    gap_probability: float = 0.25
    gap_length: tuple[float, float] = (3.0, 25.0)
    obstacle_spacing: tuple[float, float] = (12.0, 45.0)   # metres of street between road obstacles
    max_pitch_deg: float = 1.5
    max_roll_deg: float = 1.0
    bump_spacing: tuple[float, float] = (15.0, 60.0)
    exposure_jumps: tuple[float, float] = (0.7, 1.35)  # range of the gain after a jump
    jump_seconds: tuple[float, float] = (1.5, 5.0)     # time between exposure jumps
    photo_textures: tuple[str, ...] = ("brick", "grass", "gravel", "coffee", "chelsea", "astronaut", "camera")
    photo_probability: float = 0.5
    road_photos: tuple[str, ...] = ("gravel",)   # photos (of photo_textures) that may grain the asphalt
    facade_photos: tuple[str, ...] = ("brick", "gravel", "grass")  # ... that may texture a facade
    leaf_photos: tuple[str, ...] = ("grass",)    # ... and the foliage of trees and hedges
    residential_probability: float = 0.75        # narrow streets of houses, parking both sides, trees, hedges
    residential_lane_width: tuple[float, float] = (2.7, 3.3)
    close_frontage_probability: float = 0.0      # residential streets whose houses stand close (see scene)
    tall_hedges: bool = False                    # the hedges of a close street 1.6-3.6 m high (else 0.7-1.9 m)
    leafy_gardens: bool = False                  # tall hedges in every residential street, half behind low walls
    terraced_rows: bool = False                  # sides of residential streets built up as rows at the sidewalk
    narrow_sides: bool = False                   # sides of residential streets without parking, a narrow sidewalk
    single_lanes: bool = False                   # residential streets drawn as one-lane lanes (see synth.lanes)
    street_type: str = "street"                  # one of STREET_TYPES
    traffic: float = 0.0                         # moving vehicles per 100 m of lane (0: a static street)
    lead_probability: float = 0.0                # drives with a car 5-40 m ahead in the camera's lane
    large_share: float = 0.0                     # parked vehicles that are vans, box trucks, buses, trailers
    bridge_probability: float = 0.0              # drives that pass under bridges and underpasses
    people: float = 0.0                          # pedestrians per 10 m of sidewalk (cyclists: a fifth of that)
    mix: tuple[tuple[str, float], ...] = ()      # (DRIVE_TYPES name, share): each drive is one type


PRESETS: dict[str, SynthSettings] = {
    "train": SynthSettings(name="train", stream=0),
    "heldout": SynthSettings(name="heldout", stream=1),
    "heldout-wide": SynthSettings(
        name="heldout-wide", stream=2, max_speed=26.0, max_accel=6.0, max_lateral_accel=9.0, stop_probability=0.1,
        cruise_speed=(14.0, 26.0), knot_seconds=(2.0, 5.0), max_curvature=1.0 / 12.0,
        lane_width=(3.6, 4.4), lanes_per_side=(2, 3), sidewalk=(4.0, 8.0), setback_extra=(4.0, 14.0),
        gap_probability=0.35, max_pitch_deg=2.5, max_roll_deg=1.8, exposure_jumps=(0.55, 1.6),
        photo_textures=("rocket", "coins", "moon", "immunohistochemistry", "page"), photo_probability=0.6,
        road_photos=("moon",), facade_photos=("moon", "page", "coins", "rocket"), leaf_photos=(),
        residential_probability=0.0),
    "train-close": SynthSettings(name="train-close", stream=0, close_frontage_probability=0.5),
    "heldout-close": SynthSettings(name="heldout-close", stream=1, close_frontage_probability=0.5),
    "train-tall": SynthSettings(name="train-tall", stream=0, close_frontage_probability=0.5, tall_hedges=True),
    "heldout-tall": SynthSettings(name="heldout-tall", stream=1, close_frontage_probability=0.5, tall_hedges=True),
    "train-leafy": SynthSettings(name="train-leafy", stream=0, close_frontage_probability=0.5, tall_hedges=True,
                                 leafy_gardens=True),
    "heldout-leafy": SynthSettings(name="heldout-leafy", stream=1, close_frontage_probability=0.5,
                                   tall_hedges=True, leafy_gardens=True),
    "train-terraced": SynthSettings(name="train-terraced", stream=0, close_frontage_probability=0.5,
                                    tall_hedges=True, leafy_gardens=True, terraced_rows=True),
    "heldout-terraced": SynthSettings(name="heldout-terraced", stream=1, close_frontage_probability=0.5,
                                      tall_hedges=True, leafy_gardens=True, terraced_rows=True),
    "train-narrow": SynthSettings(name="train-narrow", stream=0, close_frontage_probability=0.5, tall_hedges=True,
                                  leafy_gardens=True, terraced_rows=True, narrow_sides=True),
    "heldout-narrow": SynthSettings(name="heldout-narrow", stream=1, close_frontage_probability=0.5,
                                    tall_hedges=True, leafy_gardens=True, terraced_rows=True, narrow_sides=True),
    "train-lanes": SynthSettings(name="train-lanes", stream=0, close_frontage_probability=0.5, tall_hedges=True,
                                 leafy_gardens=True, terraced_rows=True, narrow_sides=True, single_lanes=True),
    "heldout-lanes": SynthSettings(name="heldout-lanes", stream=1, close_frontage_probability=0.5,
                                   tall_hedges=True, leafy_gardens=True, terraced_rows=True, narrow_sides=True,
                                   single_lanes=True),
}
_TRAFFIC = dict(traffic=1.0, lead_probability=0.7, large_share=0.3, lane_change_probability=0.15)
_CITY = dict(street_type="city", lanes_per_side=(2, 3), lane_width=(3.0, 3.5), sidewalk=(2.5, 5.0),
             setback_extra=(0.0, 0.6), gap_probability=0.08, gap_length=(3.0, 9.0), obstacle_spacing=(60.0, 160.0),
             max_speed=16.0, cruise_speed=(0.5, 14.0), stop_probability=0.25, residential_probability=0.0,
             traffic=1.2, lead_probability=0.6, large_share=0.25, bridge_probability=0.3, people=1.0)
_ROAD = dict(street_type="road", lanes_per_side=(1, 1), lane_width=(3.0, 3.6), sidewalk=(0.6, 1.2),
             max_speed=22.0, cruise_speed=(8.0, 22.0), stop_probability=0.05, max_curvature=1.0 / 30.0,
             lane_change_probability=0.15, obstacle_spacing=(150.0, 400.0), residential_probability=0.0,
             traffic=0.5, lead_probability=0.4, large_share=0.4, bridge_probability=0.35)
PRESETS.update({
    "city": SynthSettings(name="city", stream=3, **_CITY),
    "heldout-city": SynthSettings(name="heldout-city", stream=4, **_CITY),
    "road": SynthSettings(name="road", stream=5, **_ROAD),
    "heldout-road": SynthSettings(name="heldout-road", stream=6, **_ROAD),
    "traffic": SynthSettings(name="traffic", stream=7, **_TRAFFIC),
    "heldout-traffic": SynthSettings(name="heldout-traffic", stream=8, **_TRAFFIC),
})
# The drive types of the mix: KITTI's raw categories (residential: train's residential streets with
# some traffic; campus and other: train's town streets, with traffic and a few big vehicles).
DRIVE_TYPES: dict[str, SynthSettings] = {
    "city": PRESETS["city"],
    "residential": SynthSettings(name="residential", stream=0, residential_probability=1.0, traffic=0.4,
                                 lead_probability=0.35, large_share=0.08, lane_change_probability=0.25),
    "road": PRESETS["road"],
    "campus": SynthSettings(name="campus", stream=0, residential_probability=0.0, traffic=0.5, lead_probability=0.4,
                            large_share=0.15, people=0.4),
}
MIX_SHARES = (("city", 0.3), ("residential", 0.4), ("road", 0.2), ("campus", 0.1))  # approximate, as KITTI raw
PRESETS.update({
    "kitti-mix": SynthSettings(name="kitti-mix", stream=9, mix=MIX_SHARES),
    "heldout-kitti-mix": SynthSettings(name="heldout-kitti-mix", stream=10, mix=MIX_SHARES),
})
DEFAULT_PRESET = "train"


def get_preset(name: str | SynthSettings) -> SynthSettings:
    """The preset ``name`` (a SynthSettings passes through); BadInputError for an unknown name."""
    if isinstance(name, SynthSettings):
        return name
    if name not in PRESETS:
        from undemon.errors import BadInputError
        raise BadInputError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    return PRESETS[name]


def drive_type(seed: int, index: int, preset: str | SynthSettings) -> str:
    """The type (a DRIVE_TYPES name) of drive ``index`` of a mix preset, drawn from a stream of its
    own (no other draw of the drive moves); a preset without a mix: its name."""
    import numpy as np

    cfg = get_preset(preset)
    if not cfg.mix:
        return cfg.name
    names, shares = zip(*cfg.mix)
    r = np.random.default_rng([int(seed), int(index), 7919 * cfg.stream + 1, 29]).random()
    return names[int(np.searchsorted(np.cumsum(shares) / sum(shares), r, side="right"))]


def drive_settings(seed: int, index: int, preset: str | SynthSettings) -> SynthSettings:
    """The settings that drive ``index`` is drawn with: a mix preset's drive type under the mix's
    name and random streams; any other preset as it is."""
    import dataclasses

    cfg = get_preset(preset)
    if not cfg.mix:
        return cfg
    base = DRIVE_TYPES[drive_type(seed, index, cfg)]
    return dataclasses.replace(base, name=cfg.name, stream=cfg.stream, mix=())
