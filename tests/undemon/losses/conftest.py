"""Rendered stereo video of a textured plane with exact disparity and poses, for the loss tests."""

import math

import pytest
import torch

from undemon.geometry import euler_to_matrix, render_plane

BASELINE = 0.54
PLANE_Z = 6.0


def _random_texture(seed: int):
    """Sum of random sinusoids, wavelengths 1.5-4 m (~20-50 px at 6 m): smooth but rich."""
    g = torch.Generator().manual_seed(seed)
    n = 6
    wavelength = 1.5 + 2.5 * torch.rand(3, n, generator=g, dtype=torch.float64)
    angle = 2 * math.pi * torch.rand(3, n, generator=g, dtype=torch.float64)
    phase = 2 * math.pi * torch.rand(3, n, generator=g, dtype=torch.float64)
    kx = 2 * math.pi / wavelength * torch.cos(angle)
    ky = 2 * math.pi / wavelength * torch.sin(angle)

    def texture(X, Y):
        chans = []
        for ch in range(3):
            arg = kx[ch, :, None, None, None] * X + ky[ch, :, None, None, None] * Y + phase[ch, :, None, None, None]
            chans.append(0.5 + 0.4 / n * torch.sin(arg).sum(0))
        return torch.stack(chans, dim=1)

    return texture


def _pose(rot, pos):
    C = torch.eye(4, dtype=torch.float64)
    C[:3, :3] = euler_to_matrix(torch.tensor(rot, dtype=torch.float64))
    C[:3, 3] = torch.tensor(pos, dtype=torch.float64)
    return C


def make_scene(b: int = 2, n: int = 3, h: int = 64, w: int = 128, rotate: bool = True):
    """Batch dict (contract layout) plus truth: disparity (fraction of width), T_{t->s} [B, n-1, 4, 4],
    depth (metres, both target views), left and right camera-to-world poses [B, n, 4, 4]."""
    fx = 0.58 * w
    K = torch.tensor([[fx, 0.0, (w - 1) / 2], [0.0, fx, (h - 1) / 2], [0.0, 0.0, 1.0]],
                     dtype=torch.float64)
    c = (n - 1) // 2
    rig = torch.eye(4, dtype=torch.float64)
    rig[0, 3] = BASELINE  # right camera: b metres along the left camera's x axis
    lefts, rights, Cl, Cr, T = [], [], [], [], []
    for i in range(b):
        texture = _random_texture(100 + i)
        poses = []
        for j in range(n):
            k = j - c
            rot = [0.01 * k, -0.02 * k, 0.005 * k] if rotate else [0.0, 0.0, 0.0]
            poses.append(_pose(rot, [0.15 * k * (i + 1), 0.05 * k, 0.3 * k]))
        Cl.append(torch.stack(poses))
        Cr.append(torch.stack([p @ rig for p in poses]))
        lefts.append(render_plane(texture, K.expand(n, 3, 3), Cl[-1], h, w, PLANE_Z)[0])
        rights.append(render_plane(texture, K.expand(n, 3, 3), Cr[-1], h, w, PLANE_Z)[0])
        T.append(torch.stack([torch.linalg.inv(poses[j]) @ poses[c] for j in range(n) if j != c]))
    depth_t = PLANE_Z  # both target cameras have identity rotation and z = 0
    batch = {
        "left": torch.stack(lefts).float(),
        "right": torch.stack(rights).float(),
        "K": K.expand(b, 3, 3).float().clone(),
        "baseline": torch.full((b,), BASELINE),
    }
    truth = {
        "disp": fx * BASELINE / (depth_t * w),
        "depth": depth_t,
        "T": torch.stack(T).float(),
        "C_left": torch.stack(Cl),
        "C_right": torch.stack(Cr),
    }
    return batch, truth


@pytest.fixture(scope="session")
def scene():
    """make_scene() with the defaults: B=2, n=3, 64x128, rotating and translating cameras."""
    return make_scene()


@pytest.fixture
def scene_factory():
    """make_scene itself, for other sizes."""
    return make_scene
