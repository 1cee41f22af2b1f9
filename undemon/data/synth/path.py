"""The street's centre line and the camera's drive along it (numpy).

World frame = the left camera of frame 0 (x right, y down, z forward, metres); the road is the
plane y = +1.65. The street is a planar curve of smoothly varying curvature (|curvature| <=
1/40 per metre) through the origin, heading +z there. Street coordinates: ``u`` = arc length
along the curve (0 at the origin), ``v`` = signed lateral offset, positive to the right.
The camera drives on the curve (v = 0, heading along it) with a smooth speed of 5-15 m/s and a
centimetre-sized vertical bounce; at 10 Hz that is 0.5-1.5 m and at most ~2.2 degrees a frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StreetPath", "Trajectory", "make_street", "make_trajectory", "FRAME_RATE_HZ", "MAX_CURVATURE"]

FRAME_RATE_HZ = 10.0
MAX_CURVATURE = 1.0 / 40.0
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
    """Camera-to-world poses [N, 4, 4] of the left camera (C_0 = I), times [N] s, arc lengths [N] m."""

    poses: np.ndarray
    times: np.ndarray
    u: np.ndarray


def _curvature(rng: np.random.Generator, u: np.ndarray) -> np.ndarray:
    """Piecewise-constant random curvature (straights and bends of 15-60 m), smoothed over ~20 m."""
    kappa = np.zeros_like(u)
    start = u[0]
    while start < u[-1]:
        length = rng.uniform(15.0, 60.0)
        value = 0.0 if rng.random() < 0.4 else rng.choice([-1.0, 1.0]) * rng.uniform(1 / 300, MAX_CURVATURE)
        kappa[(u >= start) & (u < start + length)] = value
        start += length
    width = int(round(20.0 / _DS))
    window = np.hanning(width)
    window /= window.sum()
    padded = np.pad(kappa, (width, width), mode="edge")
    return np.clip(np.convolve(padded, window, mode="same")[width:-width], -MAX_CURVATURE, MAX_CURVATURE)


def make_street(rng: np.random.Generator, length_ahead: float, length_behind: float = 60.0) -> StreetPath:
    """A random centre line from u = -length_behind to u = length_ahead, through the origin heading +z."""
    n_behind = int(np.ceil(length_behind / _DS))
    n_ahead = int(np.ceil(length_ahead / _DS))
    u = np.arange(-n_behind, n_ahead + 1) * _DS
    kappa = _curvature(rng, u)
    heading = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * _DS)])
    heading -= heading[n_behind]
    mid = 0.5 * (heading[1:] + heading[:-1])
    xz = np.concatenate([np.zeros((1, 2)), np.cumsum(np.stack([np.sin(mid), np.cos(mid)], axis=1) * _DS, axis=0)])
    xz -= xz[n_behind]
    return StreetPath(u=u, xz=xz, heading=heading, ds=_DS)


def _speed_profile(rng: np.random.Generator, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Knot times [K] and speeds [K] (m/s in 5..15); speeds between knots follow a cosine ease."""
    times, speeds = [0.0], [rng.uniform(6.0, 13.0)]
    while times[-1] < duration + 1.0:
        times.append(times[-1] + rng.uniform(3.0, 7.0))
        speeds.append(float(np.clip(speeds[-1] + rng.uniform(-5.0, 5.0), 5.0, 15.0)))
    return np.array(times), np.array(speeds)


def _speed(t: np.ndarray, knot_t: np.ndarray, knot_v: np.ndarray) -> np.ndarray:
    k = np.clip(np.searchsorted(knot_t, t, side="right") - 1, 0, len(knot_t) - 2)
    a = np.clip((t - knot_t[k]) / (knot_t[k + 1] - knot_t[k]), 0.0, 1.0)
    ease = 0.5 - 0.5 * np.cos(np.pi * a)
    return knot_v[k] + (knot_v[k + 1] - knot_v[k]) * ease


def make_trajectory(rng: np.random.Generator, street: StreetPath, frames: int) -> Trajectory:
    """Left-camera poses of ``frames`` frames at 10 Hz driving along ``street`` from u = 0."""
    dt = 1.0 / FRAME_RATE_HZ
    duration = (frames - 1) * dt
    amp, freq, phase = rng.uniform(0.005, 0.02), rng.uniform(0.8, 1.8), rng.uniform(0, 2 * np.pi)
    knot_t, knot_v = _speed_profile(rng, duration)  # drawn last: more frames only add knots at the end
    sub = 20
    t_fine = np.arange((frames - 1) * sub + 1) * (dt / sub)
    v_fine = _speed(t_fine, knot_t, knot_v)
    u_fine = np.concatenate([[0.0], np.cumsum(0.5 * (v_fine[1:] + v_fine[:-1]) * (dt / sub))])
    u = u_fine[::sub]
    times = np.arange(frames) * dt
    xz, heading = street.at(u)
    bounce = amp * (np.sin(2 * np.pi * freq * times + phase) - np.sin(phase))  # metres up
    poses = np.tile(np.eye(4), (frames, 1, 1))
    c, s = np.cos(heading), np.sin(heading)
    poses[:, 0, 0], poses[:, 0, 2], poses[:, 2, 0], poses[:, 2, 2] = c, s, -s, c
    poses[:, 0, 3], poses[:, 1, 3], poses[:, 2, 3] = xz[:, 0], -bounce, xz[:, 1]
    poses[0] = np.eye(4)
    return Trajectory(poses=poses, times=times, u=u)
