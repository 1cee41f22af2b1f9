"""Training throughput: images/s of full training steps (both nets, the whole loss, Adam), side by side.

Usage: python benchmarks/train_throughput.py DATA_ROOT [--widths 0.25,0.5] [--precisions fp32,bf16]
       [--compile off,on] [--freeze off,on --init MODEL] [--blocks 3] [--steps-per-block 4] [--threads 2]
       [--batch-size 4]

DATA_ROOT: an ``undemon-synth`` folder (128x256 frames). Every variant (DispNet width x precision x
loss compilation x ``--freeze-disp``; PoseNet at the same width) is a real ``Trainer`` on the same
batches (from ``--init``'s weights when given: a frozen DispNet needs them), trained
with ``Trainer.train_step``; after two warm-up steps (compilation included) the variants run in
interleaved blocks of ``--steps-per-block`` steps, so that a change in the machine's load hits all
of them alike. Prints per variant the median and best block rate (images/s) and the ratio to the
first variant; data loading (decode + resize + augmentation) is timed apart, per batch.
"""

from __future__ import annotations

import argparse
import itertools
import json
import statistics
import tempfile
import time
from pathlib import Path

import torch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("--widths", default="0.25,0.5")
    ap.add_argument("--pose-widths", default=None, help="PoseNet widths (default: same as --widths)")
    ap.add_argument("--precisions", default="fp32,bf16")
    ap.add_argument("--compile", default="off")
    ap.add_argument("--freeze", default="off", help="off,on: also time --freeze-disp (needs --init)")
    ap.add_argument("--init", type=Path, default=None, help="a model folder or checkpoint whose weights all "
                    "variants start from (its network shape; --widths must match it)")
    ap.add_argument("--blocks", type=int, default=3)
    ap.add_argument("--steps-per-block", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--batch-size", type=int, default=4)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()

    from undemon.train.config import TrainConfig
    from undemon.cpu import BF16_FLAGS, cpu_flags, cpu_model_name
    from undemon.train.trainer import Trainer

    torch.set_num_threads(args.threads)
    widths = [float(w) for w in args.widths.split(",")]
    pose_widths = [float(w) for w in args.pose_widths.split(",")] if args.pose_widths else [None]
    variants = list(itertools.product(widths, pose_widths, args.precisions.split(","),
                                      [c == "on" for c in args.compile.split(",")],
                                      [f == "on" for f in args.freeze.split(",")]))
    init = None
    if args.init is not None:
        from undemon.train.init_weights import load_init

        init = load_init(args.init)
    bf16 = [f for f in BF16_FLAGS if f in cpu_flags()]
    print(f"# {cpu_model_name()}, bf16 flags: {' '.join(bf16) or 'none'}; torch {torch.__version__}, "
          f"{args.threads} threads; 128x256, batch {args.batch_size}, 3-frame snippets, full loss", flush=True)
    tmp = Path(tempfile.mkdtemp(prefix="undemon-tput-"))
    trainers, batches = [], None
    for i, (w, pw, precision, compiled, frozen) in enumerate(variants):
        shape = dict(init.net_config) if init is not None else {}
        shape.update(height=128, width=256, width_mult=w, pose_width_mult=pw if pw is not None else w)
        cfg = TrainConfig(**shape, batch_size=args.batch_size,
                          steps=10**6, precision=precision, compile_loss=compiled, threads=args.threads,
                          augment=True, val_every=10**6, checkpoint_every=10**6, seed=0,
                          freeze_disp=frozen).validate()
        trainer = Trainer(cfg, args.data, tmp / f"v{i}", log=lambda m: None, init=init)
        if batches is None:
            it = trainer._batches()
            t0 = time.perf_counter()
            batches = [next(it) for _ in range(args.steps_per_block)]
            load_s = (time.perf_counter() - t0) / len(batches)
            print(f"data loading: {load_s * 1000:.0f} ms per batch of {args.batch_size} "
                  f"({args.batch_size / load_s:.1f} images/s, one process)", flush=True)
        t0 = time.perf_counter()
        for b in batches[:2]:
            trainer.train_step(b)
        print(f"variant {i}: DispNet x{w} PoseNet x{pw or w} {precision} compile={'on' if compiled else 'off'} "
              f"freeze-disp={'on' if frozen else 'off'} "
              f"({trainer._precision_name()}): warm-up {time.perf_counter() - t0:.1f} s", flush=True)
        trainers.append(trainer)
    rates: list[list[float]] = [[] for _ in variants]
    for block in range(args.blocks):
        for i, trainer in enumerate(trainers):
            t0 = time.perf_counter()
            for b in batches:
                trainer.train_step(b)
            rates[i].append(len(batches) * args.batch_size / (time.perf_counter() - t0))
        print(f"block {block + 1}/{args.blocks}: " + " ".join(f"{r[-1]:.1f}" for r in rates), flush=True)
    rows = []
    base = statistics.median(rates[0])
    print("\n| DispNet width | PoseNet width | precision | loss compiled | DispNet frozen | images/s median | best "
          "| vs first |")
    print("|---|---|---|---|---|---|---|---|")
    for (w, pw, precision, compiled, frozen), r in zip(variants, rates):
        med = statistics.median(r)
        rows.append({"width_mult": w, "pose_width_mult": pw or w, "precision": precision, "compile": compiled,
                     "freeze_disp": frozen, "median": med, "best": max(r), "blocks": r})
        print(f"| {w} | {pw or w} | {precision} | {'yes' if compiled else 'no'} | {'yes' if frozen else 'no'} | "
              f"{med:.1f} | {max(r):.1f} | {med / base:.2f}x |")
    if args.json:
        args.json.write_text(json.dumps({"cpu": cpu_model_name(), "threads": args.threads, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
