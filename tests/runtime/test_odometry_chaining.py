"""Odometry: with known relative poses, chaining reproduces the ground-truth trajectory exactly.

The stand-in pose source answers each window with the true T_{target->source} = inv(C_s) @ C_t
computed from a ground-truth trajectory C. Any mistake in the composition order (C @ T instead
of C @ inv(T), T_{t->s} vs T_{s->t}, which window serves which pair, the first pair for n = 3,
the tail for n = 5) breaks the 1e-9 agreement.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.runtime.odometry import Odometry, chain_trajectory
from undemon.runtime.transforms import invert_transform, pose_vec_to_mat
from undemon.snippet import target_index


def ground_truth(n: int, seed: int = 0) -> np.ndarray:
    """[n, 4, 4] camera-to-world poses of a curving, bumpy drive (C_0 = I)."""
    rng = np.random.default_rng(seed)
    poses = [np.eye(4)]
    for _ in range(n - 1):
        step = pose_vec_to_mat(np.array([0.1, 0.02, 1.0, 0.01, 0.05, 0.01]) * rng.normal(1.0, 0.5, 6))
        poses.append(poses[-1] @ step)
    return np.array(poses)


class KnownPoses:
    """Pose source that returns exact relative poses; frames are frame indices."""

    def __init__(self, gt: np.ndarray, snippet: int) -> None:
        self.gt, self.snippet, self.target_index = gt, snippet, target_index(snippet)
        self.calls: list[list[int]] = []

    def prepare(self, frame: int) -> int:
        return frame

    def relative_poses(self, window: Sequence[int]) -> np.ndarray:
        self.calls.append(list(window))
        t = window[self.target_index]
        sources = [s for i, s in enumerate(window) if i != self.target_index]
        return np.array([invert_transform(self.gt[s]) @ self.gt[t] for s in sources])  # T_{t->s}


@pytest.mark.parametrize("snippet", [2, 3, 5])
def test_chaining_reproduces_ground_truth(snippet: int) -> None:
    gt = ground_truth(40)
    source = KnownPoses(gt, snippet)
    poses = np.array(list(chain_trajectory(source, range(len(gt)))))
    assert poses.shape == gt.shape
    np.testing.assert_allclose(poses, gt, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(poses[0], np.eye(4))
    # windows are consecutive frames in time order, one per frame once full
    assert source.calls == [list(range(k, k + snippet)) for k in range(len(gt) - snippet + 1)]


def _step(yaw_deg: float, forward_m: float) -> np.ndarray:
    """Camera motion of one frame: turn ``yaw_deg`` about the camera's y axis (down), then drive forward."""
    a = np.radians(yaw_deg)
    S = np.eye(4)
    S[:3, :3] = [[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]]
    S[2, 3] = forward_m
    return S


class ConstantMotion:
    """Pose source of a camera that moves by the same step S every frame: T_{t->s} = S^-(s - t)."""

    def __init__(self, S: np.ndarray, snippet: int) -> None:
        self.S, self.snippet, self.target_index = S, snippet, target_index(snippet)

    def prepare(self, frame: int) -> int:
        return frame

    def relative_poses(self, window: Sequence[int]) -> np.ndarray:
        c = self.target_index
        return np.array([np.linalg.matrix_power(invert_transform(self.S), j - c)
                         for j in range(self.snippet) if j != c])


@pytest.mark.parametrize("snippet", [2, 3, 5])
def test_odometry_drives_a_square(snippet: int) -> None:
    """Hand-worked numbers, not fixture arithmetic: 1 m forward then a 90 degree right turn, four
    times, goes round a 1 m square, (0,0,0) -> (0,0,1) -> (1,0,1) -> (1,0,0) -> back; headings turn
    by 90 degrees a frame. C @ T instead of C @ inv(T), or T_{s->t} for T_{t->s}, ends elsewhere."""
    poses = np.array(list(chain_trajectory(ConstantMotion(_step(90.0, 1.0), snippet), range(5))))
    np.testing.assert_allclose(poses[:, :3, 3], [[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 0, 0], [0, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(poses[1, :3, 2], [1, 0, 0], atol=1e-12)  # after one turn the camera looks along +x
    np.testing.assert_allclose(poses[4, :3, :3], np.eye(3), atol=1e-12)


def test_push_emits_poses_as_they_become_known() -> None:
    gt = ground_truth(6)
    odo = Odometry(KnownPoses(gt, 3))
    counts = [len(odo.push(i)) for i in range(6)]
    assert counts == [1, 0, 2, 1, 1, 1]  # frame 0 at once; frames 1 and 2 when [0, 1, 2] is complete
    assert odo.finish() == [] and odo.poses_emitted == 6
    assert len(odo._window) == 3  # constant memory: only the last n prepared frames
    five = Odometry(KnownPoses(gt, 5))
    assert sum(len(five.push(i)) for i in range(6)) == 5 and len(five.finish()) == 1


def test_a_frame_prepared_elsewhere_is_used_as_given() -> None:
    """push(frame, prepared) skips source.prepare: the caller prepared the frame on a worker thread."""
    gt = ground_truth(7)

    class Counting(KnownPoses):
        prepared = 0

        def prepare(self, frame: int) -> int:
            self.prepared += 1
            return frame

    by_caller, by_odometry = Counting(gt, 3), Counting(gt, 3)
    a, b = Odometry(by_caller), Odometry(by_odometry)
    poses_a = [p for i in range(7) for p in a.push(object(), prepared=i)] + a.finish()
    poses_b = [p for i in range(7) for p in b.push(i)] + b.finish()
    assert by_caller.prepared == 0 and by_odometry.prepared == 7
    assert by_caller.calls == by_odometry.calls
    np.testing.assert_allclose(np.array(poses_a), np.array(poses_b), rtol=0, atol=0)


def test_pose_only_runs_leave_the_decoding_threads_their_cores() -> None:
    from undemon.runtime.odometry_job import DECODE_WORKERS, pose_only_threads

    assert DECODE_WORKERS == 2
    assert [pose_only_threads(c) for c in (1, 2, 3, 4, 16)] == [1, 1, 1, 2, 14]
    assert pose_only_threads() >= 1


def test_too_few_frames() -> None:
    odo = Odometry(KnownPoses(ground_truth(3), 3))
    odo.push(0)
    odo.push(1)
    with pytest.raises(BadInputError, match="^the sequence: 2 frames: the pose model needs at least 3$"):
        odo.finish()
    single = Odometry(KnownPoses(ground_truth(3), 3))
    assert len(single.push(0)) == 1  # the identity, as frames come
    with pytest.raises(BadInputError, match="^stream: 1 frame: the pose model needs at least 3$"):
        single.finish("stream")  # one frame is no trajectory: refused as well


def test_the_frame_count_rule_is_the_pose_models_snippet(tmp_path: Path) -> None:
    """``check_sequence_length``: a folder's frames, and a video's decoded frames where its
    container's count is short, against the snippet length; one line naming the input."""
    import cv2

    from undemon.runtime.inputs import open_sequence
    from undemon.runtime.odometry import check_frame_count, check_sequence_length

    check_frame_count(2, 2, "x")
    with pytest.raises(BadInputError, match="^x: 4 frames: the pose model needs at least 5$"):
        check_frame_count(4, 5, "x")
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(3):
        cv2.imwrite(str(folder / f"{i}.png"), np.full((16, 16, 3), 40 * i, np.uint8))
    check_sequence_length(open_sequence(folder), 3)
    with pytest.raises(BadInputError, match=f"^{folder}: 3 frames: the pose model needs at least 5$"):
        check_sequence_length(open_sequence(folder), 5)
    video = tmp_path / "v.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 5, (16, 16))
    for i in range(2):
        writer.write(np.full((16, 16, 3), 60 * i, np.uint8))
    writer.release()
    with pytest.raises(BadInputError, match=f"^{video}: 2 frames: the pose model needs at least 3$"):
        check_sequence_length(open_sequence(video), 3)


@pytest.mark.parametrize("snippet", [3, 5])
def test_both_directions_reproduces_ground_truth(snippet: int) -> None:
    """Exact relative poses stay exact when each step is the mean of its two estimates."""
    gt = ground_truth(30)
    poses = np.array(list(chain_trajectory(KnownPoses(gt, snippet), range(len(gt)), both_directions=True)))
    np.testing.assert_allclose(poses, gt, rtol=0, atol=1e-9)


class OppositeErrors(KnownPoses):
    """Each window's forward step T_{t->t+1} is 0.1 m too long along z and its backward step
    T_{t->t-1} belongs to a motion 0.1 m too short: one-way chaining drifts, the mean does not."""

    def relative_poses(self, window: Sequence[int]) -> np.ndarray:
        out = super().relative_poses(window)
        t = window[self.target_index]
        sources = [s for i, s in enumerate(window) if i != self.target_index]
        for i, s in enumerate(sources):
            if abs(s - t) == 1:
                step = out[i] if s > t else invert_transform(out[i])  # T_{k->k+1} of the pair
                step = step.copy()
                step[2, 3] += 0.1 if s > t else -0.1
                out[i] = step if s > t else invert_transform(step)
        return out


def test_both_directions_cancels_opposite_errors() -> None:
    n = 12
    gt = np.array([np.eye(4)] * n)
    for k in range(1, n):
        gt[k] = gt[k - 1] @ invert_transform(_step(0.0, 1.0))  # straight: 1 m a frame, C_{k+1} = C_k inv(T)
    one_way = np.array(list(chain_trajectory(OppositeErrors(gt, 3), range(n))))
    both = np.array(list(chain_trajectory(OppositeErrors(gt, 3), range(n), both_directions=True)))
    # the middle pairs (1..n-3) are averaged; the first (only the first window's backward step) and
    # the last (only the last window's forward step) keep their one error each, and they cancel here
    np.testing.assert_allclose(both[:, :3, 3], gt[:, :3, 3] + np.outer(np.r_[0, [0.1] * (n - 2), 0], [0, 0, 1]),
                               atol=1e-12)
    assert abs(one_way[-1, 2, 3] - gt[-1, 2, 3]) > 0.5  # one-way: 0.1 m a frame of drift
    assert abs(both[-1, 2, 3] - gt[-1, 2, 3]) < 1e-12


def test_both_directions_emits_each_pose_one_frame_later() -> None:
    gt = ground_truth(6)
    odo = Odometry(KnownPoses(gt, 3), both_directions=True)
    counts = [len(odo.push(i)) for i in range(6)]
    assert counts == [1, 0, 1, 1, 1, 1]
    assert len(odo.finish()) == 1 and odo.poses_emitted == 6
    five = Odometry(KnownPoses(gt, 5), both_directions=True)
    assert sum(len(five.push(i)) for i in range(6)) == 4 and len(five.finish()) == 2


def test_both_directions_needs_a_frame_before_the_target() -> None:
    with pytest.raises(BadInputError, match="frame before the target"):
        Odometry(KnownPoses(ground_truth(3), 2), both_directions=True)
