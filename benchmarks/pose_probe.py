"""Pose-net probe runs (benchmarks/training.md): the PoseNet alone, exact depth, temporal loss only.

Usage: python benchmarks/pose_probe.py DATA_ROOT CONFIGS_JSON [--train 00,01,02,03,04] [--test 05]

DATA_ROOT: an ``undemon-synth --layout odometry`` folder. CONFIGS_JSON: a list of
``ProbeConfig`` fields, e.g. '[{"steps": 1000, "scales": 4}]'. For each
config, trains a fresh PoseNet on the --train drives and prints one JSON line: the config, the
seconds taken, the last loss, and per drive (the first train drive and the test drive) the
Pearson correlation of predicted vs true per-frame step (t -> t+1) and their means and spreads.

Pose-net probe: train the PoseNet alone through the temporal loss with exact depth.

A diagnosis tool (``benchmarks/training.md``) and the guard of ``tests/test_pose_probe_script.py``: with the
rendered depth in place of the DispNet's, the temporal loss holds everything the pose net needs,
so a pose net whose per-frame step does not follow the true step cannot blame the depth.

Drives are KITTI odometry folders with exact ground truth (``undemon-synth``): ``image_2``,
``depth_2`` (metres x 256, 0 = nothing rendered), ``calib.txt`` and ``poses/NN.txt``.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from undemon.data.kitti_layout import odometry_snippets
from undemon.data.snippets import read_rgb
from undemon.eval.pose_metrics import length_correlation
from undemon.formats import read_depth_png, read_kitti_poses
from undemon.geometry.intrinsics import scale_intrinsics
from undemon.geometry.pose import pose_vec_to_mat
from undemon.losses.temporal import temporal_loss
from undemon.nets.pose_net import TRANSLATION_SCALE, PoseNet
from undemon.preprocess import resize, to_chw_unit
from undemon.snippet import target_first_order

__all__ = ["ProbeDrive", "ProbeConfig", "load_probe_drive", "train_pose_probe", "step_lengths", "pearson"]

FAR_M = 1000.0  # depth given to pixels with no rendered surface (sky): they barely move


@dataclass(frozen=True)
class ProbeDrive:
    """One drive's snippets at the probe size.

    ``frames`` [N, 3n, H, W] float32 target first; ``depth`` [N, 1, H, W] metres of each target;
    ``T`` [N, n-1, 4, 4] true T_{target->source}; ``K`` [3, 3] pixels at H x W.
    """

    frames: torch.Tensor
    depth: torch.Tensor
    T: torch.Tensor
    K: torch.Tensor


@dataclass
class ProbeConfig:
    """Probe training knobs: steps of ``batch_size`` snippets, Adam ``lr``, PoseNet width."""

    steps: int = 300
    batch_size: int = 4
    lr: float = 1e-4
    width_mult: float = 0.25
    min_channels: int = 8
    translation_scale: float = TRANSLATION_SCALE  # the PoseNet's factor on its translation head (training's default)
    seed: int = 0
    threads: int = 0
    log_every: int = 50
    scales: int = 4  # the temporal loss at full, 1/2, 1/4, 1/8 size (as in training)
    normalize_input: bool = False
    history: list[dict[str, float]] = field(default_factory=list)


def load_probe_drive(root: Path, sequence: str, height: int, width: int, snippet: int = 3) -> ProbeDrive:
    """The snippets of ``root/sequences/<sequence>`` with exact depth and poses (see the module doc)."""
    root = Path(root)
    sources = odometry_snippets(root, snippet, sequences=[sequence])
    poses = read_kitti_poses(root / "poses" / f"{sequence}.txt")
    order = target_first_order(snippet)
    frames, depths, Ts = [], [], []
    for src in sources:
        idx = [int(p.stem) for p in src.left]
        images = [to_chw_unit(read_rgb(p), height, width) for p in src.left]
        frames.append(np.concatenate([images[i] for i in order]))
        depth = read_depth_png(src.gt_depth).astype(np.float32)
        depth = np.where(depth > 0, depth, FAR_M)
        depths.append(resize(depth, width, height)[None])
        C_t = poses[idx[order[0]]]
        Ts.append(np.stack([np.linalg.inv(poses[idx[i]]) @ C_t for i in order[1:]]))
    K = sources[0].camera.scaled(width, height).matrix
    return ProbeDrive(torch.from_numpy(np.stack(frames)), torch.from_numpy(np.stack(depths)),
                      torch.from_numpy(np.stack(Ts)).float(), torch.from_numpy(K).float())


def _cat(drives: list[ProbeDrive]) -> ProbeDrive:
    return ProbeDrive(torch.cat([d.frames for d in drives]), torch.cat([d.depth for d in drives]),
                      torch.cat([d.T for d in drives]), drives[0].K)


def train_pose_probe(drives: list[ProbeDrive], cfg: ProbeConfig, log: Callable[[str], None] = print) -> PoseNet:
    """A fresh PoseNet trained ``cfg.steps`` steps on ``drives`` by the temporal loss alone.

    Depth is the drives' exact depth; the loss is ``temporal_loss`` (SSIM + L1 under the
    Charbonnier penalty, the training defaults) summed over ``cfg.scales`` sizes (frames and
    depth area-downsampled, K scaled), as in training. Appends
    ``{"step", "loss"}`` records to ``cfg.history``.
    """
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    data = _cat(drives)
    n = data.frames.shape[1] // 3
    h, w = data.frames.shape[-2:]
    net = PoseNet(n, h, w, cfg.width_mult, cfg.min_channels, translation_scale=cfg.translation_scale)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, betas=(0.9, 0.99))
    gen = torch.Generator().manual_seed(cfg.seed)
    t0 = time.perf_counter()
    for step in range(1, cfg.steps + 1):
        pick = torch.randint(len(data.frames), (cfg.batch_size,), generator=gen)
        frames, depth = data.frames[pick], data.depth[pick]
        T = pose_vec_to_mat(net(frames))
        loss = frames.new_zeros(())
        for s in range(cfg.scales):
            size = (h >> s, w >> s)
            f_s = frames if s == 0 else F.interpolate(frames, size=size, mode="area")
            d_s = depth if s == 0 else F.interpolate(depth, size=size, mode="area")
            K = scale_intrinsics(data.K.expand(cfg.batch_size, 3, 3), 0.5**s, 0.5**s)
            sources = list(f_s[:, 3:].unflatten(1, (n - 1, 3)).unbind(1))
            loss = loss + temporal_loss(f_s[:, :3], sources, d_s, T, K)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        if step % cfg.log_every == 0 or step == cfg.steps:
            cfg.history.append({"step": step, "loss": float(loss.detach())})
            log(f"probe step {step}/{cfg.steps} loss {float(loss.detach()):.4f} ({time.perf_counter() - t0:.0f} s)")
    return net


@torch.no_grad()
def step_lengths(net: torch.nn.Module, drive: ProbeDrive, forward_index: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """(predicted, true) translation lengths [N] metres of T_{target->source} for one source.

    ``forward_index`` picks the source (default the last: t -> t+1 for n = 3).
    """
    was = net.training
    net.eval()
    pred = torch.cat([net(drive.frames[i:i + 32]) for i in range(0, len(drive.frames), 32)])
    net.train(was)
    pred_len = pred[:, forward_index, :3].norm(dim=-1).numpy()
    true_len = drive.T[:, forward_index, :3, 3].norm(dim=-1).numpy()
    return pred_len.astype(np.float64), true_len.astype(np.float64)


def pearson(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of predicted and true step lengths [N] (metres), the evaluation's
    ``length_correlation``: NaN when either is constant. A pose net that predicts one step for
    every frame follows nothing, and NaN fails every ``r > x`` check the probe is judged by."""
    return length_correlation(a, b)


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
