import pytest
import torch

from undemon.errors import BadInputError
from undemon.geometry import depth_to_disparity, disparity_to_depth


def test_disparity_to_depth_known_value():
    # KITTI-like: fx = 721.5 px at W = 1242, b = 0.54 m; 0.1 of the width is 124.2 px
    disp = torch.full((1, 1, 2, 3), 0.1)
    depth = disparity_to_depth(disp, 721.5, 0.54, 1242)
    torch.testing.assert_close(depth, torch.full_like(disp, 721.5 * 0.54 / 124.2))


def test_depth_independent_of_resolution():
    disp = torch.rand(2, 1, 4, 5) * 0.3 + 1e-3
    full = disparity_to_depth(disp, 720.0, 0.54, 1240)
    quarter = disparity_to_depth(disp, 180.0, 0.54, 310)
    torch.testing.assert_close(full, quarter)


def test_per_batch_tensors_broadcast_and_round_trip():
    disp = torch.rand(3, 1, 4, 5) * 0.3 + 1e-3
    fx = torch.tensor([100.0, 200.0, 300.0])
    b = torch.tensor([0.5, 0.54, 0.6])
    depth = disparity_to_depth(disp, fx, b, 128)
    for i in range(3):
        expected = fx[i] * b[i] / (disp[i] * 128)
        torch.testing.assert_close(depth[i], expected)
    torch.testing.assert_close(depth_to_disparity(depth, fx, b, 128), disp)


def test_bad_fx_shape():
    with pytest.raises(BadInputError, match="fx"):
        disparity_to_depth(torch.ones(2, 1, 3, 3), torch.ones(3), 0.5, 10)
