"""Pose-net probe runs (benchmarks/training.md): the PoseNet alone, exact depth, temporal loss only.

Usage: python benchmarks/pose_probe.py DATA_ROOT CONFIGS_JSON [--train 00,01,02,03,04] [--test 05]

DATA_ROOT: an ``undemon-synth --layout odometry`` folder. CONFIGS_JSON: a list of
``undemon.train.pose_probe.ProbeConfig`` fields, e.g. '[{"steps": 1000, "scales": 4}]'. For each
config, trains a fresh PoseNet on the --train drives and prints one JSON line: the config, the
seconds taken, the last loss, and per drive (the first train drive and the test drive) the
Pearson correlation of predicted vs true per-frame step (t -> t+1) and their means and spreads.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from undemon.train.pose_probe import ProbeConfig, load_probe_drive, pearson, step_lengths, train_pose_probe


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("configs")
    ap.add_argument("--train", default="00,01,02,03,04")
    ap.add_argument("--test", default="05")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    train = [load_probe_drive(args.data, s, 128, 256) for s in args.train.split(",")]
    test = load_probe_drive(args.data, args.test, 128, 256)
    for fields in json.loads(args.configs):
        cfg = ProbeConfig(**{"threads": args.threads, **fields})
        t0 = time.time()
        net = train_pose_probe(train, cfg, log=lambda _: None)
        rows = {}
        for name, drive in ((f"train{args.train.split(',')[0]}", train[0]), (f"test{args.test}", test)):
            p, t = step_lengths(net, drive)
            rows[name] = {"r": round(pearson(p, t), 3), "pred_mean": round(float(p.mean()), 3),
                          "true_mean": round(float(t.mean()), 3), "true_std": round(float(t.std()), 3),
                          "pred_std": round(float(p.std()), 3)}
        print(json.dumps({"cfg": fields, "s": round(time.time() - t0), "loss": cfg.history[-1]["loss"], **rows}),
              flush=True)


if __name__ == "__main__":
    main()
