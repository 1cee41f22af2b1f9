"""One synthetic drive: scene, trajectory, rig and a per-frame renderer (numpy).

Everything is a deterministic function of (preset, seed, sequence index): the same arguments give
the same scene, poses and pixels on any run; each preset salts its random streams, so drives of
the ``heldout`` presets never share random numbers with ``train`` drives of any seed. The image size only changes the
camera. A longer drive
starts with the same poses as a shorter one, and with the same pixels while both fit the same
street (its length grows in steps of 200 m; otherwise only the street's far end, 250 m or more
ahead, can differ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from undemon.camera import Camera
from undemon.data.synth.bridges import cover_gain
from undemon.data.synth.lens import PLAIN, Lens, apply_lens, draw_lens
from undemon.data.synth.lidar import velodyne_points
from undemon.data.synth.path import Trajectory, make_street, make_trajectory
from undemon.data.synth.presets import DEFAULT_PRESET, SynthSettings, drive_settings
from undemon.data.synth.render import render_view, right_pose
from undemon.data.synth.rig import BASELINE_M, synth_camera, velo_to_cam
from undemon.data.synth.scene import RoadLayout, Scene, make_scene, road_layout

__all__ = ["SynthSequence", "SynthFrame", "make_sequence", "drive_layout", "render_sequence_frames"]

_STREET_STEP_M = 200.0
_AUTO_LEVEL = (70.0, 115.0)  # grey levels the auto exposure aims frame 0's mean at (KITTI's frame 000008: 89)
_AUTO_GAIN = (0.6, 2.2)
_AE_EVERY, _AE_RAMP = 20, 10  # frames between meterings, frames the gain takes to follow one


@dataclass(frozen=True)
class SynthFrame:
    """One rendered frame: ``left``/``right`` uint8 RGB [H, W, 3], ``depth`` float32 [H, W] metres
    (inf = sky), ``velodyne`` float32 [N, 4] (x, y, z, reflectance) in the velodyne frame."""

    left: np.ndarray
    right: np.ndarray
    depth: np.ndarray
    velodyne: np.ndarray


@dataclass(frozen=True)
class SynthSequence:
    """A drive of ``frames`` frames at 10 Hz; ``trajectory.poses[i]`` is left camera i in frame 0's."""

    seed: int
    index: int
    scene: Scene
    trajectory: Trajectory
    camera: Camera
    baseline_m: float
    velo_to_cam: np.ndarray
    exposures: np.ndarray
    supersample: int = 1
    stream: int = 0  # the preset's salt (presets.SynthSettings.stream): the sensor noise draws on it too
    lens: Lens = PLAIN  # vignetting, blur, noise, JPEG of this drive's camera (undemon.data.synth.lens)

    @property
    def frames(self) -> int:
        return int(self.trajectory.poses.shape[0])

    def render(self, i: int) -> SynthFrame:
        """Render frame ``i`` (left, right, left depth, velodyne scan)."""
        pose = self.trajectory.poses[i]
        scene = self.scene.at_frame(i)  # the movers where they are in frame i
        rgb_l, hits, grey = render_view(scene, pose, self.camera, self.supersample)
        rgb_r, _, _ = render_view(scene, right_pose(pose, self.baseline_m), self.camera, self.supersample)
        rng = np.random.default_rng([self.seed, self.index, i, 1, 7919 * self.stream + 1])
        exposure = float(self.exposures[i])
        left = apply_lens(rgb_l, self.lens, exposure, rng)
        right = apply_lens(rgb_r, self.lens, exposure, rng)
        depth = hits.depth.astype(np.float32)
        # The scan draws on its own stream: the lens (its noise and JPEG draws) never moves it.
        scan_rng = np.random.default_rng([self.seed, self.index, i, 2, 7919 * self.stream + 1])
        scan = velodyne_points(depth, grey, self.camera, self.velo_to_cam, scan_rng)
        return SynthFrame(left=left, right=right, depth=depth, velodyne=scan)


def _auto_exposure(scene: Scene, pose: np.ndarray, target: float) -> float:
    """The camera's gain at ``pose``: the view's mean brightness (a preview at a fixed 160x48, so
    the gain does not depend on the image size) brought to ``target`` grey levels, within
    ``_AUTO_GAIN``; KITTI's camera exposes each scene so, a shaded street as brightly as an open one."""
    preview = render_view(scene, pose, synth_camera(160, 48), blur_sigma=0.0)[0]
    level = 255.0 * float(np.mean(preview))
    return float(np.clip(target / max(level, 1e-3), *_AUTO_GAIN))


def _auto_exposure_track(scene: Scene, poses: np.ndarray, target: float) -> np.ndarray:
    """[N] gain per frame of a slow, causal auto exposure: metered at frames 0, 20, 40, ...; after
    each metering the gain moves (geometrically) to the new value over the next ``_AE_RAMP`` frames.

    The gain of frame i depends on frames <= i only, so a shorter drive is a prefix of a longer one.
    """
    n = len(poses)
    metered = np.array([_auto_exposure(scene.at_frame(k), poses[k], target) for k in range(0, n, _AE_EVERY)])
    i = np.arange(n)
    k = i // _AE_EVERY
    prev = metered[np.maximum(k - 1, 0)]
    a = np.where(k == 0, 1.0, np.clip((i - k * _AE_EVERY) / _AE_RAMP, 0.0, 1.0))
    return prev * (metered[k] / prev) ** a


def _drive_streams(seed: int, index: int, cfg: SynthSettings) -> tuple[np.random.Generator, list[np.random.Generator]]:
    """The drive's root stream and its street, path, scene and layout streams."""
    root = np.random.default_rng([int(seed), int(index), 7919 * cfg.stream + 1])
    return root, [np.random.default_rng(int(s)) for s in root.integers(0, 2 ** 63 - 1, size=4)]


def _street_length(cfg: SynthSettings, frames: int) -> float:
    """Metres of street: at least 250 m beyond the last frame (at most max_speed / 10 m a frame), in
    steps of 200 m so that drives of similar length share the very same street."""
    return float(_STREET_STEP_M * np.ceil((cfg.max_speed / 10.0 * frames + 260.0) / _STREET_STEP_M))


def drive_layout(seed: int, index: int, frames: int, preset: str | SynthSettings = DEFAULT_PRESET) -> RoadLayout:
    """The road layout of ``make_sequence(seed, index, frames, ...)`` (residential, close frontage,
    lanes, curbs), without building its scene: milliseconds instead of seconds."""
    cfg = drive_settings(seed, index, preset)
    _, streams = _drive_streams(seed, index, cfg)
    return road_layout(streams[3], cfg, _street_length(cfg, frames))[0]


def make_sequence(seed: int, index: int, frames: int, height: int, width: int, supersample: int = 1,
                  preset: str | SynthSettings = DEFAULT_PRESET, photos: bool = True,
                  lens: bool = True) -> SynthSequence:
    """The sequence ``index`` of generator seed ``seed``: ``frames`` frames at ``width`` x ``height``.

    ``preset``: a name of ``undemon.data.synth.presets.PRESETS``; ``photos=False`` renders with
    the procedural textures only (no scikit-image needed); ``lens=False``: no vignetting, blur or
    JPEG (light sensor noise only), the same scene and depth.
    """
    cfg = drive_settings(seed, index, preset)  # a mix preset: this drive's type
    root, (street_rng, path_rng, scene_rng, layout_rng) = _drive_streams(seed, index, cfg)
    texture_seed = int(root.integers(1 << 30))
    drive_lens = draw_lens(np.random.default_rng(int(root.integers(0, 2 ** 63 - 1))))
    target_level = float(np.random.default_rng(int(root.integers(0, 2 ** 63 - 1))).uniform(*_AUTO_LEVEL))
    length = _street_length(cfg, frames)
    street = make_street(street_rng, length_ahead=length + 10.0, max_curvature=cfg.max_curvature)
    layout = road_layout(layout_rng, cfg, length)
    trajectory = make_trajectory(path_rng, street, frames, cfg, lane_width=layout[0].lane_width,
                                 lanes=layout[0].lanes, lane_changes=not layout[0].single_lane)
    scene = make_scene(scene_rng, street, u_hi=length, texture_seed=texture_seed, settings=cfg,
                       trajectory=trajectory, photos=photos, layout=layout)
    camera = synth_camera(width, height)
    gain = _auto_exposure_track(scene, trajectory.poses, target_level)
    exposures = gain * np.asarray(scene.lighting.exposure(trajectory.times))
    if scene.covers:  # the auto exposure opens under bridges
        exposures = exposures * cover_gain(trajectory.times, trajectory.u, scene.covers)
    return SynthSequence(seed=int(seed), index=int(index), scene=scene, trajectory=trajectory, camera=camera,
                         baseline_m=BASELINE_M, velo_to_cam=velo_to_cam(),
                         exposures=exposures,
                         supersample=supersample,
                         stream=cfg.stream, lens=drive_lens if lens else PLAIN)


def render_sequence_frames(count: int, height: int, width: int, seed: int = 0, index: int = 0,
                           preset: str = DEFAULT_PRESET, photos: bool = True) -> list[np.ndarray]:
    """The left images (uint8 RGB [H, W, 3]) of the first ``count`` frames of a synthetic drive."""
    seq = make_sequence(seed, index, count, height, width, preset=preset, photos=photos)
    return [seq.render(i).left for i in range(count)]
