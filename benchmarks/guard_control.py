"""Control of tests/undemon/train/test_pose_probe.py: the same probe with the paper's 0.1 factor and with 1.0.

Usage: python benchmarks/guard_control.py  (renders /tmp/pp2; prints one line per factor)
"""
from pathlib import Path
import numpy as np
from undemon.data.synth import generate
from undemon.train.pose_probe import ProbeConfig, load_probe_drive, pearson, step_lengths, train_pose_probe
root = Path("/tmp/pp2")  # the test fixture: 1 drive, 40 frames, seed 11, procedural textures
generate(root, layout="odometry", sequences=1, frames=40, height=128, width=256, seed=11, photos=False)
d = load_probe_drive(root, "00", 128, 256)
for ts in (0.1, 1.0):
    cfg = ProbeConfig(steps=300, batch_size=4, lr=1e-4, width_mult=0.25, translation_scale=ts, seed=0, threads=1, log_every=100)
    net = train_pose_probe([d], cfg, log=lambda _: None)
    p, t = step_lengths(net, d)
    print(f"translation_scale {ts}: r {pearson(p, t):.3f} pred mean {p.mean():.3f} true mean {t.mean():.3f} pred std {p.std():.3f} true std {t.std():.3f} loss {cfg.history[0]['loss']:.4f} -> {cfg.history[-1]['loss']:.4f}", flush=True)
