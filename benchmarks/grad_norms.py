"""Gradient norms that each loss term sends to the PoseNet and the DispNet (benchmarks/training.md).

Usage: python benchmarks/grad_norms.py DATA_ROOT [CHECKPOINT ...] [--batches 4] [--width-mult 0.25]

DATA_ROOT is an ``undemon-synth`` folder; without a checkpoint the networks are freshly
initialised (seed 0) at ``--width-mult`` and 128x256. For every checkpoint (or the fresh init), the
same ``--batches`` training batches (batch 4, no augmentation) go through ``UndemonLoss`` with one
term switched on at a time; prints, per term, the mean L2 norm of the gradient over all PoseNet
parameters, over the translation head, and over all DispNet parameters, plus the term's value.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from torch.utils.data import DataLoader

from undemon.data.kitti_layout import find_snippets
from undemon.data.snippets import StereoSnippets
from undemon.losses import LossWeights, UndemonLoss
from undemon.snippet import target_first_order, target_index
from undemon.train.checkpoint import build_networks, load_checkpoint

TERMS = {
    "spatial": dict(spatial=1.0, temporal=0.0, smoothness=0.0, lr_consistency=0.0),
    "temporal": dict(spatial=0.0, temporal=1.0, smoothness=0.0, lr_consistency=0.0),
    "smooth": dict(spatial=0.0, temporal=0.0, smoothness=0.1, lr_consistency=0.0),
    "lr": dict(spatial=0.0, temporal=0.0, smoothness=0.0, lr_consistency=1.0),
}


def _norm(params) -> float:
    grads = [p.grad.detach().flatten() for p in params if p.grad is not None]
    return float(torch.cat(grads).norm()) if grads else 0.0


def measure(disp_net, pose_net, batches, snippet: int) -> dict[str, dict[str, float]]:
    c, order = target_index(snippet), target_first_order(snippet)
    out = {}
    for term, weights in TERMS.items():
        loss_fn = UndemonLoss(LossWeights(**weights))
        rows = []
        for batch in batches:
            disp_net.zero_grad(set_to_none=True)
            pose_net.zero_grad(set_to_none=True)
            disps = disp_net(batch["left"][:, c])
            poses = pose_net(batch["left"][:, order].flatten(1, 2))
            total, _ = loss_fn(disps, batch, poses)
            total.backward()
            rows.append((float(total), _norm(pose_net.parameters()), _norm(pose_net.translation.parameters()),
                         _norm(disp_net.parameters())))
        mean = [sum(r[i] for r in rows) / len(rows) for i in range(4)]
        out[term] = {"value": mean[0], "pose_grad": mean[1], "pose_translation_grad": mean[2],
                     "disp_grad": mean[3]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("checkpoints", type=Path, nargs="*")
    ap.add_argument("--batches", type=int, default=4)
    ap.add_argument("--width-mult", type=float, default=0.25)
    args = ap.parse_args()
    torch.manual_seed(0)
    data = StereoSnippets(find_snippets(args.data, 3, "train"), 128, 256)
    batches = [b for _, b in zip(range(args.batches), DataLoader(data, batch_size=4, shuffle=True,
                                                                  generator=torch.Generator().manual_seed(0)))]
    runs = [(str(p), load_checkpoint(p)) for p in args.checkpoints] or [("init", None)]
    for name, state in runs:
        cfg = state["config"] if state else {"height": 128, "width": 256, "width_mult": args.width_mult,
                                             "snippet": 3, "min_channels": 16}
        disp, pose = build_networks(dict(cfg, pose_width_mult=cfg.get("pose_width_mult") or cfg["width_mult"]))
        if state:
            disp.load_state_dict(state["disp_net"])
            pose.load_state_dict(state["pose_net"])
        result = measure(disp, pose, batches, 3)
        print(json.dumps({"checkpoint": name, "step": state["step"] if state else 0, "terms": result}), flush=True)


if __name__ == "__main__":
    main()
