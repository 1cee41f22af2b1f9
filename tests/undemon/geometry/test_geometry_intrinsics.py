import numpy as np
import pytest
import torch

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.geometry import intrinsics_pyramid, scale_intrinsics


def _k(fx, fy, cx, cy):
    return torch.tensor([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]], dtype=torch.float64)


def test_scale_intrinsics_matches_camera_scaled():
    cam = Camera(721.5, 710.0, 609.6, 172.9, 1242, 375)
    small = cam.scaled(512, 256)
    K = torch.stack([_k(cam.fx, cam.fy, cam.cx, cam.cy)] * 2)
    Ks = scale_intrinsics(K, 512 / 1242, 256 / 375)
    assert Ks.shape == (2, 3, 3)
    np.testing.assert_allclose(Ks[1].numpy(), small.matrix, rtol=1e-12)
    # the input is not modified
    assert K[0, 0, 0].item() == pytest.approx(721.5)


def test_intrinsics_pyramid_halves_per_level():
    K = _k(100.0, 90.0, 64.0, 32.0).expand(3, 3, 3)
    levels = intrinsics_pyramid(K, num_scales=4)
    assert len(levels) == 4
    for s, Ks in enumerate(levels):
        f = 0.5**s
        # pixel centres at integer coordinates: c' = (c + 0.5) * f - 0.5
        expected = _k(100.0 * f, 90.0 * f, 64.5 * f - 0.5, 32.5 * f - 0.5)
        torch.testing.assert_close(Ks, expected.expand(3, 3, 3))


def test_intrinsics_bad_shape():
    with pytest.raises(BadInputError, match="scale_intrinsics"):
        scale_intrinsics(torch.eye(4), 0.5, 0.5)
    with pytest.raises(BadInputError, match="num_scales"):
        intrinsics_pyramid(torch.eye(3), 0)


def test_scaling_maps_the_principal_point_as_a_pixel_centre():
    """cx' = (cx + 0.5) * s - 0.5: the image centre stays the centre, the first pixel's edge stays the edge."""
    cam = Camera(100.0, 100.0, (640 - 1) / 2, (480 - 1) / 2, 640, 480)
    half = cam.scaled(320, 240)
    assert (half.cx, half.cy) == ((320 - 1) / 2, (240 - 1) / 2)
    K = scale_intrinsics(_k(100.0, 100.0, -0.5, -0.5), 0.25, 0.5)
    assert (K[0, 2].item(), K[1, 2].item()) == (-0.5, -0.5)
    assert (K[0, 0].item(), K[1, 1].item()) == (25.0, 50.0)
