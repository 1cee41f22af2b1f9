"""The pose network's mirror consistency: the mirror of the frames and of the motions, and the term."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from undemon.errors import BadInputError
from undemon.losses.mirror_consistency import mirror_about_columns, mirror_consistency_loss, mirror_poses
from undemon.runtime.mirror import mirror_about
from undemon.runtime.transforms import euler_to_matrix, mirror_transform, pose_vec_to_mat


def test_frames_mirror_as_the_runtime_mirrors_them() -> None:
    rng = np.random.default_rng(0)
    frames = rng.random((2, 3, 8, 20), dtype=np.float32)
    cx = np.array([9.37, 11.0])
    got = mirror_about_columns(torch.from_numpy(frames), torch.tensor(cx)).numpy()
    for b in range(2):
        np.testing.assert_allclose(got[b], mirror_about(frames[b], cx[b]), atol=1e-5)


def test_an_integer_axis_is_an_exact_column_flip_and_mirroring_twice_gives_the_frames_back() -> None:
    frames = torch.rand(1, 9, 4, 16)
    flipped = mirror_about_columns(frames, torch.tensor([7.5]))  # 2 cx = 15 = W - 1: the flip of all columns
    assert torch.equal(flipped, frames.flip(-1))
    twice = mirror_about_columns(mirror_about_columns(frames, torch.tensor([6.0])), torch.tensor([6.0]))
    assert torch.allclose(twice[..., :13], frames[..., :13])  # columns whose mirror lies inside the image


def test_mirrored_poses_are_the_runtimes_mirrored_transforms() -> None:
    rng = np.random.default_rng(1)
    for vec in rng.normal(0.0, [0.3, 0.1, 1.0, 0.02, 0.05, 0.01], size=(5, 6)):
        mirrored = mirror_poses(torch.tensor(vec)).numpy()
        np.testing.assert_allclose(pose_vec_to_mat(mirrored), mirror_transform(pose_vec_to_mat(vec)), atol=1e-12)
        np.testing.assert_allclose(euler_to_matrix(mirrored[3:]), mirror_transform(pose_vec_to_mat(vec))[:3, :3],
                                   atol=1e-12)


def test_the_term_is_zero_for_mirrored_motions_and_weighs_metres_and_degrees_alike() -> None:
    poses = torch.tensor([[[0.2, -0.01, 0.9, 0.003, -0.02, 0.001], [-0.2, 0.01, -0.9, -0.003, 0.02, -0.001]]])
    assert float(mirror_consistency_loss(poses, mirror_poses(poses))) == pytest.approx(0.0, abs=1e-9)
    off_t = mirror_poses(poses).clone()
    off_t[..., 0] += 0.3                                      # 0.3 m in tx of both sources
    off_r = mirror_poses(poses).clone()
    off_r[..., 4] += math.radians(0.3)                        # 0.3 degrees in ry of both sources
    expected = 0.5 * 0.3 / 3                                  # half of the mean over three components
    assert float(mirror_consistency_loss(poses, off_t)) == pytest.approx(expected, rel=1e-5)
    assert float(mirror_consistency_loss(poses, off_r)) == pytest.approx(expected, rel=1e-5)


def test_shapes_are_checked() -> None:
    with pytest.raises(BadInputError, match=r"\[B, C, H, W\] and cx \[B\]"):
        mirror_about_columns(torch.zeros(2, 3, 4, 5), torch.zeros(3))
    with pytest.raises(BadInputError, match="of one shape"):
        mirror_consistency_loss(torch.zeros(1, 2, 6), torch.zeros(1, 1, 6))
