"""The street's centre line and the camera's drive along it (numpy).

World frame = the left camera of frame 0 (x right, y down, z forward, metres); the road is the
plane y = +1.65. The street is a planar curve of piecewise-constant, lightly smoothed curvature
(both signs, radius down to the preset's limit, 15 m for ``train``) through the origin, heading
+z there. Street coordinates: ``u`` = arc length along the curve (0 at the origin), ``v`` =
signed lateral offset, positive to the right.

The camera drives in a lane (v = 0 is its starting lane; lane changes move it by whole lane
widths to the left over 15-30 m), heading along its path. Its speed follows random targets
every 1-4 s between 0 (stops, held 0.5-3 s) and the preset's maximum (20 m/s = 2 m a frame for
``train``), with a limited acceleration and a speed cap in curves, so the step length changes
within a drive and does not follow the scene. Bumps on the road pitch and roll the camera
(damped oscillations at ~1.5 Hz) and move it up and down by centimetres; frame 0 has no
pitch, roll or offset, so its pose is the identity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from undemon.data.synth.presets import SynthSettings, get_preset

__all__ = ["StreetPath", "Trajectory", "make_street", "make_trajectory", "rotation_ypr", "FRAME_RATE_HZ",
           "MAX_CURVATURE"]

FRAME_RATE_HZ = 10.0
MAX_CURVATURE = 1.0 / 12.0  # the largest of any preset
_DS = 0.05  # sampling step of the centre line, metres


@dataclass(frozen=True)
class StreetPath:
    """Centre line sampled every ``ds`` metres: ``u`` [M], ``xz`` [M, 2] world (x, z), ``heading`` [M] rad.

    Heading 0 = +z; positive headings turn towards +x (right). Forward = (sin h, cos h),
    right = (cos h, -sin h) in (x, z).
    """

    u: np.ndarray
    xz: np.ndarray
    heading: np.ndarray
    ds: float
    kappa: np.ndarray | None = None   # [M] curvature, 1/m (positive: turning right)

    def at(self, u: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """(xz [..., 2], heading [...]) at arc lengths ``u`` (linear interpolation)."""
        u = np.asarray(u, dtype=np.float64)
        f = np.clip((u - self.u[0]) / self.ds, 0, len(self.u) - 1.000001)
        i = np.floor(f).astype(np.int64)
        w = f - i
        xz = self.xz[i] * (1 - w)[..., None] + self.xz[i + 1] * w[..., None]
        return xz, self.heading[i] * (1 - w) + self.heading[i + 1] * w

    def to_world(self, u: np.ndarray | float, v: np.ndarray | float) -> np.ndarray:
        """World (x, z) [..., 2] of street coordinates (u along, v lateral, metres)."""
        xz, h = self.at(u)
        v = np.asarray(v, dtype=np.float64)
        return xz + np.stack([np.cos(h), -np.sin(h)], axis=-1) * v[..., None]


@dataclass(frozen=True)
class Trajectory:
    """Camera-to-world poses [N, 4, 4] of the left camera (C_0 = I), times [N] s, arc lengths [N] m.

    ``speed`` [N] m/s, ``pitch``/``roll`` [N] rad (the camera's, included in ``poses``),
    ``lane_u``/``lane_v`` [M]: the camera path's lateral offset v (metres) as a function of u.
    """

    poses: np.ndarray
    times: np.ndarray
    u: np.ndarray
    speed: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    lane_u: np.ndarray
    lane_v: np.ndarray

    def lateral(self, u: np.ndarray | float) -> np.ndarray:
        """Lateral offset v (metres) of the camera path at arc lengths ``u``."""
        return np.interp(u, self.lane_u, self.lane_v)


def _curvature(rng: np.random.Generator, u: np.ndarray, max_curvature: float) -> np.ndarray:
    """Piecewise-constant random curvature (straights and bends of 10-50 m), smoothed over ~8 m."""
    kappa = np.zeros_like(u)
    start = u[0]
    while start < u[-1]:
        length = rng.uniform(10.0, 50.0)
        sharp = rng.random() < 0.3
        low = max_curvature * 0.4 if sharp else 1 / 300
        value = 0.0 if rng.random() < 0.35 else rng.choice([-1.0, 1.0]) * rng.uniform(low, max_curvature if sharp
                                                                                       else max_curvature * 0.4)
        kappa[(u >= start) & (u < start + length)] = value
        start += length
    width = int(round(8.0 / _DS))
    window = np.hanning(width)
    window /= window.sum()
    padded = np.pad(kappa, (width, width), mode="edge")
    return np.clip(np.convolve(padded, window, mode="same")[width:-width], -max_curvature, max_curvature)


def make_street(rng: np.random.Generator, length_ahead: float, length_behind: float = 60.0,
                max_curvature: float = 1.0 / 15.0) -> StreetPath:
    """A random centre line from u = -length_behind to u = length_ahead, through the origin heading +z."""
    n_behind = int(np.ceil(length_behind / _DS))
    n_ahead = int(np.ceil(length_ahead / _DS))
    u = np.arange(-n_behind, n_ahead + 1) * _DS
    kappa = _curvature(rng, u, max_curvature)
    heading = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * _DS)])
    heading -= heading[n_behind]
    mid = 0.5 * (heading[1:] + heading[:-1])
    xz = np.concatenate([np.zeros((1, 2)), np.cumsum(np.stack([np.sin(mid), np.cos(mid)], axis=1) * _DS, axis=0)])
    xz -= xz[n_behind]
    return StreetPath(u=u, xz=xz, heading=heading, ds=_DS, kappa=kappa)


def _speed_profile(rng: np.random.Generator, duration: float, cfg: SynthSettings) -> tuple[np.ndarray, np.ndarray]:
    """Knot times [K] and target speeds [K] (m/s); stops are two knots at 0 (held 0.5-3 s)."""
    times, speeds = [0.0], [rng.uniform(5.0, 0.8 * cfg.max_speed)]
    while times[-1] < duration + 1.0:
        gap = rng.uniform(*cfg.knot_seconds)
        if rng.random() < cfg.stop_probability:
            times += [times[-1] + gap, times[-1] + gap + rng.uniform(0.5, 3.0)]
            speeds += [0.0, 0.0]
        else:
            times.append(times[-1] + gap)
            speeds.append(rng.uniform(*cfg.cruise_speed))
    return np.array(times), np.array(speeds)


def _speed(t: np.ndarray, knot_t: np.ndarray, knot_v: np.ndarray) -> np.ndarray:
    k = np.clip(np.searchsorted(knot_t, t, side="right") - 1, 0, len(knot_t) - 2)
    a = np.clip((t - knot_t[k]) / (knot_t[k + 1] - knot_t[k]), 0.0, 1.0)
    ease = 0.5 - 0.5 * np.cos(np.pi * a)
    return knot_v[k] + (knot_v[k + 1] - knot_v[k]) * ease


def _lanes(rng: np.random.Generator, u_max: float, lane_width: float, lanes: int,
           probability: float) -> tuple[np.ndarray, np.ndarray]:
    """(u [M], v [M]) of the camera path's lateral offset: lane changes over 15-30 m, none before u = 5 m."""
    u = np.arange(-60.0, u_max + 1.0, 0.25)
    v = np.zeros_like(u)
    lane, start = 0, 5.0 + rng.uniform(0.0, 40.0)
    while start < u_max:
        if rng.random() < probability:
            target = int(rng.choice([j for j in range(max(lanes, 2)) if j != lane]))
            length = rng.uniform(15.0, 30.0)
            a = np.clip((u - start) / length, 0.0, 1.0)
            v = np.where(u >= start, -lane_width * (lane + (target - lane) * (0.5 - 0.5 * np.cos(np.pi * a))), v)
            lane, start = target, start + length
        start += rng.uniform(30.0, 90.0)
    return u, v


def rotation_ypr(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """[N, 3, 3] camera-to-world rotations Ry(yaw) @ Rx(pitch) @ Rz(roll) (camera x right, y down, z forward)."""
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    n = np.size(yaw)
    Ry, Rx, Rz = np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    Ry[:, 0, 0], Ry[:, 0, 2], Ry[:, 1, 1], Ry[:, 2, 0], Ry[:, 2, 2] = cy, sy, 1.0, -sy, cy
    Rx[:, 0, 0], Rx[:, 1, 1], Rx[:, 1, 2], Rx[:, 2, 1], Rx[:, 2, 2] = 1.0, cp, -sp, sp, cp
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = cr, -sr, sr, cr, 1.0
    return Ry @ Rx @ Rz


def _damped(t: np.ndarray, t0: np.ndarray, amp: np.ndarray, freq: float = 1.5, decay: float = 2.5) -> np.ndarray:
    """Sum over events (t0 [E], amp [E]) of amp * exp(-decay dt) sin(2 pi freq dt) for dt = t - t0 > 0."""
    dt = t[:, None] - t0[None, :]
    on = dt > 0
    dt = np.where(on, dt, 0.0)
    return (np.where(on, amp[None, :] * np.exp(-decay * dt) * np.sin(2 * np.pi * freq * dt), 0.0)).sum(axis=1)


def _bump_positions(rng: np.random.Generator, u_max: float, cfg: SynthSettings) -> np.ndarray:
    """[B] arc lengths (m) of the road's bumps up to ``u_max``, ``cfg.bump_spacing`` apart."""
    bumps = []
    b = rng.uniform(*cfg.bump_spacing) * 0.5
    while b < u_max:
        bumps.append(b)
        b += rng.uniform(*cfg.bump_spacing)
    return np.array(bumps)


def make_trajectory(rng: np.random.Generator, street: StreetPath, frames: int,
                    settings: SynthSettings | str = "train", lane_width: float = 3.5, lanes: int = 1,
                    lane_changes: bool = True) -> Trajectory:
    """Left-camera poses of ``frames`` frames at 10 Hz driving along ``street`` from u = 0;
    ``lane_changes=False``: the camera keeps to its lane (a one-lane road)."""
    cfg = get_preset(settings)
    dt = 1.0 / FRAME_RATE_HZ
    duration = (frames - 1) * dt
    amp, wavelength, phase = rng.uniform(0.003, 0.012), rng.uniform(6.0, 15.0), rng.uniform(0, 2 * np.pi)
    lane_rng, bump_rng = (np.random.default_rng(int(x)) for x in rng.integers(0, 2 ** 63 - 1, size=2))
    knot_t, knot_v = _speed_profile(rng, duration, cfg)  # drawn last: more frames only add knots at the end
    sub = 20
    dtf = dt / sub
    t_fine = np.arange((frames - 1) * sub + 1) * dtf
    target = _speed(t_fine, knot_t, knot_v)
    kappa = np.abs(street.kappa) if street.kappa is not None else np.zeros_like(street.u)
    u_fine = np.zeros_like(t_fine)
    v_fine = np.zeros_like(t_fine)
    u_now, v_now = 0.0, min(target[0], np.sqrt(cfg.max_lateral_accel / max(np.interp(0.0, street.u, kappa), 1e-6)))
    dv = cfg.max_accel * dtf
    for n in range(t_fine.size):  # rate-limited speed, capped in curves
        cap = np.sqrt(cfg.max_lateral_accel / max(float(np.interp(u_now, street.u, kappa)), 1e-6))
        v_now = max(0.0, min(max(min(target[n], cap), v_now - dv), v_now + dv)) if n else v_now
        if target[n] == 0.0 and v_now <= dv:
            v_now = 0.0
        u_fine[n], v_fine[n] = u_now, v_now
        u_now += v_now * dtf
    u = u_fine[::sub]
    speed = v_fine[::sub]
    times = np.arange(frames) * dt
    lane_u, lane_v = _lanes(lane_rng, float(street.u[-1]), lane_width, lanes,
                            cfg.lane_change_probability if lane_changes else 0.0)
    # The path's world positions and headings, sampled along u.
    path_xz = street.to_world(lane_u, lane_v)
    d = np.gradient(path_xz, lane_u, axis=0)
    path_h = np.unwrap(np.arctan2(d[:, 0], d[:, 1]))
    xz = np.stack([np.interp(u, lane_u, path_xz[:, 0]), np.interp(u, lane_u, path_xz[:, 1])], axis=1)
    heading = np.interp(u, lane_u, path_h)
    # Bumps: damped pitch / roll / heave oscillations starting when the camera reaches them.
    bumps = _bump_positions(bump_rng, float(street.u[-1]), cfg)
    n_b = bumps.size
    pitch_amp = np.deg2rad(cfg.max_pitch_deg) * bump_rng.uniform(0.3, 1.0, n_b) * bump_rng.choice([-1.0, 1.0], n_b)
    roll_amp = np.deg2rad(cfg.max_roll_deg) * bump_rng.uniform(0.2, 1.0, n_b) * bump_rng.choice([-1.0, 1.0], n_b)
    heave_amp = bump_rng.uniform(0.01, 0.04, n_b)
    reached = bumps <= u_fine[-1]
    idx = np.searchsorted(u_fine, bumps[reached])
    t_b = t_fine[np.minimum(idx, t_fine.size - 1)]
    strength = np.clip(v_fine[np.minimum(idx, t_fine.size - 1)] / 8.0, 0.2, 1.0)
    pitch = _damped(times, t_b, pitch_amp[reached] * strength)
    roll = _damped(times, t_b, roll_amp[reached] * strength, freq=1.2)
    bounce = _damped(times, t_b, heave_amp[reached] * strength)
    bounce += amp * (np.sin(2 * np.pi * u / wavelength + phase) - np.sin(phase))  # road roughness, metres up
    poses = np.tile(np.eye(4), (frames, 1, 1))
    poses[:, :3, :3] = rotation_ypr(heading - heading[0], pitch, roll)
    poses[:, 0, 3], poses[:, 1, 3], poses[:, 2, 3] = xz[:, 0], -bounce, xz[:, 1]
    poses[0] = np.eye(4)
    return Trajectory(poses=poses, times=times, u=u, speed=speed, pitch=pitch, roll=roll, lane_u=lane_u,
                      lane_v=lane_v)
