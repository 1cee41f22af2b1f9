"""Velodyne -> sparse depth map on hand-placed points (monodepth / KITTI devkit convention)."""

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.eval.velodyne_gt import velodyne_to_depth_map

H, W = 60, 100
P2 = np.array([[80.0, 0.0, 50.0, 4.0], [0.0, 80.0, 30.0, 0.0], [0.0, 0.0, 1.0, 0.003]])
R0 = np.eye(3)
# velodyne (x fwd, y left, z up) -> camera (x right, y down, z fwd), lidar 0.3 m above camera
V2C = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, -0.3], [1.0, 0.0, 0.0, 0.0], [0, 0, 0, 1.0]])


def _velo_point_for(u: float, v: float, z_proj: float) -> np.ndarray:
    """A velodyne point that projects to pixel (u, v) with homogeneous depth z_proj."""
    M = P2 @ V2C  # R0 = I
    # solve M[:, :3] X = [u z, v z, z] - M[:, 3]
    rhs = np.array([u * z_proj, v * z_proj, z_proj]) - M[:, 3]
    xyz = np.linalg.solve(M[:, :3], rhs)
    return np.array([*xyz, 0.5])


def test_points_land_on_rounded_pixels_with_the_devkit_offset():
    pts = np.stack([_velo_point_for(20.0, 10.0, 12.0), _velo_point_for(70.4, 45.6, 30.0)])
    d1 = velodyne_to_depth_map(pts, P2, R0, V2C, H, W)  # pixel_offset = 1 (KITTI / monodepth)
    assert d1.dtype == np.float32 and d1.shape == (H, W)
    assert np.count_nonzero(d1) == 2
    assert d1[9, 19] == pytest.approx(12.0, rel=1e-6)   # round(20) - 1, round(10) - 1
    assert d1[45, 69] == pytest.approx(30.0, rel=1e-6)  # round(70.4) - 1 = 69, round(45.6) - 1 = 45
    d0 = velodyne_to_depth_map(pts, P2, R0, V2C, H, W, pixel_offset=0)
    assert d0[10, 20] == pytest.approx(12.0, rel=1e-6) and d0[46, 70] == pytest.approx(30.0, rel=1e-6)


def test_depth_is_the_third_homogeneous_coordinate():
    pt = _velo_point_for(40.0, 20.0, 10.0)
    # camera z of this point is 10 - P2[2, 3]; the map holds the projected z (monodepth)
    cam = V2C @ np.array([*pt[:3], 1.0])
    assert cam[2] == pytest.approx(10.0 - 0.003)
    d = velodyne_to_depth_map(pt[None], P2, R0, V2C, H, W)
    assert d[19, 39] == pytest.approx(10.0, rel=1e-6)


def test_duplicates_keep_the_nearest_and_filters():
    pts = np.stack([
        _velo_point_for(30.0, 30.0, 25.0),
        _velo_point_for(30.2, 29.8, 8.0),   # same pixel, nearer: kept
        _velo_point_for(30.1, 30.3, 40.0),  # same pixel, farther
        _velo_point_for(0.2, 5.0, 10.0),    # round(0.2) - 1 = -1: outside
        _velo_point_for(100.2, 5.0, 10.0),  # round(100.2) - 1 = 99: last column, inside
        _velo_point_for(50.0, 61.0, 10.0),  # row 60: outside
    ])
    behind = np.array([[-5.0, 0.0, 0.0, 1.0]])  # x < 0 in the velodyne frame: dropped
    d = velodyne_to_depth_map(np.vstack([pts, behind]), P2, R0, V2C, H, W)
    assert d[29, 29] == pytest.approx(8.0, rel=1e-6)
    assert d[4, 99] == pytest.approx(10.0, rel=1e-6)
    assert np.count_nonzero(d) == 2


def test_rectifying_rotation_is_applied():
    a = np.deg2rad(2.0)
    R = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    pt = np.array([[20.0, 0.0, -0.3, 1.0]])  # straight ahead of the camera, z = 20 m
    d = velodyne_to_depth_map(pt, P2, R, V2C, H, W, pixel_offset=0)
    x, z = 20.0 * np.sin(a), 20.0 * np.cos(a)
    u = (80.0 * x + 50.0 * z + 4.0) / (z + 0.003)
    assert d[30, int(round(u))] == pytest.approx(z + 0.003, rel=1e-6)


def test_bad_shapes():
    with pytest.raises(BadInputError, match=r"\[N, 4\]"):
        velodyne_to_depth_map(np.zeros((5, 2)), P2, R0, V2C, H, W)
    with pytest.raises(BadInputError, match="velo_to_cam"):
        velodyne_to_depth_map(np.zeros((5, 4)), P2, R0, np.eye(3), H, W)
