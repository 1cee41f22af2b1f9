"""One streaming odometry for every method (``undemon.runtime.odometer``) and the API's ``method=``,
with real onnxruntime sessions of the bundled model on samples/sequence."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import undemon.runtime as ud
from undemon.errors import BadInputError
from undemon.eval.pose_metrics import path_length
from undemon.formats import read_kitti_poses
from undemon.odometry_methods import CHOICES, DEFAULT
from undemon.runtime.geometric import GeometricOdometry
from undemon.runtime.odometer import DepthOdometer, check_method, make_odometer, needs_depth
from undemon.runtime.odometry import Odometry

SEQUENCE = Path(__file__).resolve().parents[2] / "samples" / "sequence"


@pytest.fixture(scope="module")
def model() -> ud.Model:
    return ud.Model.load(backend="onnxruntime", precision="fp32")


def test_the_methods_and_their_odometers(model: ud.Model) -> None:
    assert CHOICES == ("auto", "network", "geometric") and DEFAULT in CHOICES
    assert isinstance(make_odometer("network", model.pose_source()), Odometry)
    for method, fallback in (("auto", "network"), ("geometric", "previous")):
        odo = make_odometer(method, model.pose_source(), model.depth_estimator())
        assert isinstance(odo, DepthOdometer) and isinstance(odo.geometric, GeometricOdometry)
        assert odo.geometric.fallback == fallback and needs_depth(method)
    assert not needs_depth("network")
    with pytest.raises(BadInputError, match=r"^odometry method must be one of auto, network, geometric, got 'pnp'$"):
        check_method("pnp")
    with pytest.raises(BadInputError, match="got 'pnp'"):
        model.odometry(SEQUENCE, method="pnp")


def test_every_method_gives_one_pose_per_frame_and_geometry_the_sample_length(model: ud.Model) -> None:
    """samples/sequence (20 frames, 11.29 m): the geometric methods' path is within 3% of the truth."""
    truth = path_length(read_kitti_poses(SEQUENCE / "poses_gt.txt"))
    for method in CHOICES:
        traj = model.odometry(SEQUENCE, method=method)
        assert traj.poses.shape == (20, 4, 4) and np.isfinite(traj.poses).all()
        np.testing.assert_allclose(traj.poses[0], np.eye(4))
        if method != "network":
            assert abs(traj.path_length_m / truth - 1) < 0.03, (method, traj.path_length_m, truth)


def test_a_list_of_arrays_streams_like_a_folder(model: ud.Model) -> None:
    """Arrays carry no calibration file: with the folder's camera given, the odometer gives the folder's poses."""
    from undemon.formats.calib import camera_from_odometry_calib
    from undemon.formats.image import read_image

    frames = [read_image(p) for p in sorted((SEQUENCE / "image_2").glob("*.png"))]
    camera, _ = camera_from_odometry_calib(SEQUENCE / "calib.txt", frames[0].shape[1], frames[0].shape[0])
    odo = model.odometer("auto", camera)
    poses = np.stack([p for f in frames for p in odo.push(f)] + odo.finish())
    np.testing.assert_allclose(poses, model.odometry(SEQUENCE, method="auto").poses, atol=1e-9)
    assert odo.summary().startswith("steps: geometric 19, pose network 0")
