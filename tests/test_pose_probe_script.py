"""benchmarks/pose_probe.py, the pose-collapse guard: with exact depth, the PoseNet's steps follow
the true steps.

The bundled model of 2026-12-13 predicted ~1 m a frame whatever the car did. With the rendered
depth in place of the DispNet's, the temporal loss alone must teach a small PoseNet, in a few
hundred steps on one tiny drive with stops and speed changes, per-frame steps that correlate
with the true ones; with the paper's 0.1 factor on the translation head (under Adam at lr 1e-4) the steps stay
near zero for longer than this whole test (benchmarks/training.md), so the test runs the probe
with training's own default factor and fails when that default goes back to 0.1.
"""

from __future__ import annotations

import numpy as np
import pytest
from benchmark_scripts import load_benchmark

from undemon.data.synth import generate
from undemon.nets import PoseNet
from undemon.train.config import TrainConfig

_probe = load_benchmark("pose_probe")
ProbeConfig, load_probe_drive, pearson = _probe.ProbeConfig, _probe.load_probe_drive, _probe.pearson
step_lengths, train_pose_probe = _probe.step_lengths, _probe.train_pose_probe


@pytest.fixture(scope="module")
def tiny_drive(tmp_path_factory: pytest.TempPathFactory):
    root = tmp_path_factory.mktemp("pose_probe")
    generate(root, layout="odometry", sequences=1, frames=40, height=128, width=256, seed=11, photos=False)
    return load_probe_drive(root, "00", 128, 256)


def test_tiny_drive_has_speed_changes(tiny_drive) -> None:
    true = tiny_drive.T[:, -1, :3, 3].norm(dim=-1).numpy()
    assert true.std() > 0.15 and true.max() - true.min() > 0.5  # a constant step would not fit


@pytest.mark.slow
def test_pose_steps_follow_the_true_steps_with_exact_depth(tiny_drive) -> None:
    # training's default factor, whatever it is: the probe, the trainer and the network share it
    default = TrainConfig().pose_translation_scale
    assert ProbeConfig().translation_scale == default == PoseNet().translation_scale
    cfg = ProbeConfig(steps=300, batch_size=4, lr=1e-4, width_mult=0.25, seed=0, threads=1, log_every=100)
    net = train_pose_probe([tiny_drive], cfg, log=lambda _: None)
    pred, true = step_lengths(net, tiny_drive)
    assert cfg.history[-1]["loss"] < cfg.history[0]["loss"]
    r = pearson(pred, true)
    # measured 2026-12-15: r 0.51, mean 1.15 vs 1.21 m, spread 0.175 vs 0.173 m; with the paper's
    # 0.1 factor the same run gives r -0.08 and a mean step of 0.27 m (benchmarks/training.md)
    assert r > 0.3, f"predicted steps do not follow the true steps: r = {r:.2f}"
    assert abs(np.mean(pred) / np.mean(true) - 1) < 0.3, (np.mean(pred), np.mean(true))
    assert np.std(pred) > 0.4 * np.std(true), (np.std(pred), np.std(true))
