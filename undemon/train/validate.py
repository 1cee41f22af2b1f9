"""Held-out validation during training: metric depth from the left disparity vs ground truth."""

from __future__ import annotations

import numpy as np
import torch
from torch.nn import functional as F

from undemon.data.snippets import StereoSnippets
from undemon.disparity import depth_from_disparity_fraction
from undemon.snippet import target_index

__all__ = ["validate_depth"]


@torch.no_grad()
def validate_depth(disp_net: torch.nn.Module, dataset: StereoSnippets, device: torch.device,
                   max_samples: int = 64, max_depth: float = 80.0) -> dict[str, float] | None:
    """Mean depth metrics (abs_rel, sq_rel, rmse, rmse_log, d1..d3) over up to ``max_samples`` targets.

    Depth Z = f_x b / (d W) with f_x, W at the network size (d is a fraction of width, so the
    same at the ground truth's size); no median scaling. None when no sample has ground truth.
    """
    from undemon.eval.depth_metrics import compute_depth_metrics

    was_training = disp_net.training
    disp_net.eval()
    c = target_index(len(dataset.sources[0].left))
    rows = []
    step = max(1, len(dataset) // max_samples)
    for index in list(range(0, len(dataset), step))[:max_samples]:
        sample = dataset[index]
        gt = sample["depth_gt"].numpy()
        valid = (gt > 1e-3) & (gt < max_depth)
        if valid.sum() < 10:
            continue
        disp = disp_net(sample["left"][c:c + 1].to(device))[0][:, :1].float()
        disp = F.interpolate(disp, size=gt.shape, mode="bilinear", align_corners=False)[0, 0].cpu().numpy()
        K = sample["K"].numpy()
        depth = depth_from_disparity_fraction(disp, float(K[0, 0]), float(sample["baseline"]), dataset.width)
        depth = np.clip(np.nan_to_num(depth, nan=max_depth), 1e-3, max_depth)
        rows.append(compute_depth_metrics(gt[valid], depth[valid]))
    disp_net.train(was_training)
    if not rows:
        return None
    return {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
