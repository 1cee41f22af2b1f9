"""Procedural 2-D texture primitives (numpy): lattice value noise, fBm, filtered pulse trains.

Everything is a pure function of its inputs (coordinates in metres on a surface, an integer
seed), so any view of the same surface point gets the same value. ``footprint`` is the size of a
pixel on the surface (metres); detail finer than about two pixels fades to its mean, which
keeps distant textures from aliasing. Lattice values come from a fixed 256 x 256 table of
uniform random numbers, offset per seed and octave.
"""

from __future__ import annotations

import numpy as np

__all__ = ["hash2", "value_noise", "fbm", "pulse_coverage"]

_N = 256
_TABLE = np.random.default_rng(20240607).random((_N + 1, _N + 1), dtype=np.float32)
_TABLE[_N, :] = _TABLE[0, :]
_TABLE[:, _N] = _TABLE[:, 0]
_FLAT = _TABLE.ravel()
_STRIDE = _N + 1


def _offsets(seed: int) -> tuple[int, int]:
    h = (int(seed) * 0x9E3779B1 + 0x7F4A7C15) & 0xFFFFFFFF
    return h & 0xFF, (h >> 8) & 0xFF


def hash2(ix: np.ndarray, iy: np.ndarray, seed: int) -> np.ndarray:
    """Integer lattice coordinates (any integer or integral float arrays) -> float32 in [0, 1)."""
    ox, oy = _offsets(seed)
    jx = (np.asarray(ix).astype(np.int64) + ox) & (_N - 1)
    jy = (np.asarray(iy).astype(np.int64) * 7 + (np.asarray(ix).astype(np.int64) >> 8) + oy) & (_N - 1)
    return _FLAT[jy * _STRIDE + jx]


def value_noise(x: np.ndarray, y: np.ndarray, seed: int) -> np.ndarray:
    """Smooth value noise in [0, 1) with unit lattice spacing (float32, shape of ``x``); period 256."""
    ox, oy = _offsets(seed)
    fx, fy = np.floor(x), np.floor(y)
    tx = (x - fx).astype(np.float32, copy=False)
    ty = (y - fy).astype(np.float32, copy=False)
    ix = (fx.astype(np.int32) + ox) & (_N - 1)
    iy = (fy.astype(np.int32) + oy) & (_N - 1)
    base = iy * _STRIDE + ix
    a = _FLAT[base]
    b = _FLAT[base + 1]
    base += _STRIDE
    c = _FLAT[base]
    d = _FLAT[base + 1]
    tx = tx * tx * (3 - 2 * tx)
    ty = ty * ty * (3 - 2 * ty)
    top = a + (b - a) * tx
    return top + (c + (d - c) * tx - top) * ty


def fbm(x: np.ndarray, y: np.ndarray, seed: int, base_freq: float, octaves: int,
        footprint: np.ndarray | float = 0.0, gain: float = 0.5) -> np.ndarray:
    """Fractal sum of value noise, values around [0, 1] with mean 0.5 (float32).

    Octave ``o`` has frequency ``base_freq * 2**o`` cycles per metre and amplitude ``gain**o``;
    it fades out between 0.25 and 0.5 cycles per ``footprint``.
    """
    x, y = np.asarray(x), np.asarray(y)
    fp = np.broadcast_to(np.asarray(footprint, dtype=np.float32), x.shape)
    total = np.zeros(x.shape, np.float32)
    norm = 0.0
    amp = 1.0
    for o in range(octaves):
        freq = base_freq * (2.0 ** o)
        norm += amp
        weight = np.clip(np.float32(2.0) - np.float32(4.0 * freq) * fp, 0.0, 1.0)
        active = np.flatnonzero(weight.ravel() > 0)
        if active.size == weight.size:
            n = value_noise(x * freq + 17.3 * o, y * freq - 9.1 * o, seed + 101 * o)
            total += np.float32(amp) * weight * (n - np.float32(0.5))
        elif active.size:  # only where this octave is not filtered away
            xa, ya = x.ravel()[active], y.ravel()[active]
            n = value_noise(xa * freq + 17.3 * o, ya * freq - 9.1 * o, seed + 101 * o)
            total.ravel()[active] += np.float32(amp) * weight.ravel()[active] * (n - np.float32(0.5))
        amp *= gain
    return np.float32(0.5) + total / np.float32(norm)


def pulse_coverage(x: np.ndarray, period: float | np.ndarray, start: float | np.ndarray,
                   width: float | np.ndarray, footprint: np.ndarray | float) -> np.ndarray:
    """Box-filtered periodic pulse: the fraction of [x - fp/2, x + fp/2] inside pulses.

    The pulses are [start + k * period, start + k * period + width] for every integer k
    (metres); the result is exact for a box filter of width ``footprint`` (float32 in [0, 1]).
    """
    x = np.asarray(x)
    dt = np.float32 if x.dtype == np.float32 else np.float64
    fp = np.maximum(np.asarray(footprint, dtype=dt), dt(1e-6))
    half = fp * dt(0.5)
    period = np.asarray(period, dtype=dt)
    start = np.asarray(start, dtype=dt)
    width = np.asarray(width, dtype=dt)

    def integral(t: np.ndarray) -> np.ndarray:
        s = t - start
        k = np.floor(s / period)
        return k * width + np.clip(s - k * period, dt(0.0), width)

    return ((integral(x + half) - integral(x - half)) / fp).astype(np.float32, copy=False)
