"""Does the stereo loss prefer the true far field? The left image's photometric error, above and
below the horizon, rebuilt from the right image with a checkpoint's disparity against the exact one.

For frames of synthetic drives (raw layout, with exact depth PNGs), this computes the per-pixel
appearance map of the training loss (SSIM + L1 under the Charbonnier penalty, paper weights)
between the left image and the right image warped by

- the checkpoint's left disparity at full resolution (scale 0), and the same scaled by 0.5 and 2,
- the exact disparity (f_x b / (depth W), fraction of width) where the depth is known, the
  checkpoint's elsewhere (sky),

and reports the mean error over the pixels with exact depth above and below the horizon (the
principal point's row), and the predicted over true depth there (median). If the exact
disparity's error above the horizon is clearly lower than the prediction's, the loss points to
the truth and the network does not reach it; if not, the loss cannot tell them apart there.

    python benchmarks/far_field_photometric.py CHECKPOINT DATA_ROOT --drives 0000,0005 --frames 10,30,50
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from undemon.data.snippets import read_rgb
from undemon.formats.depth_png import read_depth_png
from undemon.geometry.disparity import depth_to_disparity, disparity_to_depth
from undemon.geometry.warp import reconstruct_left
from undemon.losses.appearance import appearance_map
from undemon.preprocess import to_chw_unit
from undemon.train.checkpoint import build_networks, load_checkpoint


def _image(path: Path, height: int, width: int) -> torch.Tensor:
    """[1, 3, H, W] float32 in [0, 1] (RGB), read as the training loader reads a frame."""
    return torch.from_numpy(to_chw_unit(read_rgb(path), height, width))[None]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("data", type=Path, help="a raw-layout root (DATE/DATE_drive_NNNN_sync/...)")
    parser.add_argument("--drives", default="0000,0003,0007,0010,0015")
    parser.add_argument("--frames", default="10,30,50,70,90")
    parser.add_argument("--out", type=Path, help="also write the figures as JSON here")
    args = parser.parse_args(argv)

    state = load_checkpoint(args.checkpoint)
    disp_net, _ = build_networks(state["config"])
    disp_net.load_state_dict(state["disp_net"])
    disp_net.eval()
    cam = state["camera"]
    fx, width, height = float(cam["fx"]), int(cam["width"]), int(cam["height"])
    baseline = float(state["baseline_m"])
    horizon = int(round(float(cam["cy"])))

    date = next(p for p in sorted(args.data.iterdir()) if p.is_dir() and (p / "calib_cam_to_cam.txt").is_file())
    variants = ("pred", "pred x0.5", "pred x2", "exact")
    sums = {region: {v: 0.0 for v in variants} for region in ("above", "below")}
    counts = {"above": 0, "below": 0}
    ratios: dict[str, list[np.ndarray]] = {"above": [], "below": []}
    for drive in args.drives.split(","):
        folder = date / f"{date.name}_drive_{drive}_sync"
        for frame in args.frames.split(","):
            name = f"{int(frame):010d}.png"
            left = _image(folder / "image_02" / "data" / name, height, width)
            right = _image(folder / "image_03" / "data" / name, height, width)
            depth = torch.from_numpy(read_depth_png(folder / "proj_depth" / "groundtruth" / "image_02" / name))
            with torch.no_grad():
                pred = disp_net(left)[0][:, :1]
            valid = depth > 0
            exact_disp = depth_to_disparity(depth.clamp(min=1e-3)[None, None], fx, baseline, width)
            exact = torch.where(valid, exact_disp[0, 0], pred[0, 0])[None, None]
            maps = {}
            for v, d in (("pred", pred), ("pred x0.5", pred * 0.5), ("pred x2", pred * 2.0), ("exact", exact)):
                with torch.no_grad():
                    maps[v] = appearance_map(reconstruct_left(right, d), left).mean(1)[0]  # [H, W]
            rows = torch.arange(depth.shape[0])[:, None].expand_as(depth)
            pred_depth = disparity_to_depth(pred, fx, baseline, width)[0, 0]
            for region, mask in (("above", valid & (rows < horizon)), ("below", valid & (rows >= horizon))):
                counts[region] += int(mask.sum())
                for v in variants:
                    sums[region][v] += float(maps[v][mask].sum())
                ratios[region].append((pred_depth[mask] / depth[mask]).numpy())
    result = {"checkpoint": args.checkpoint.name, "step": int(state["step"]), "drives": args.drives,
              "frames": args.frames, "horizon_row": horizon, "regions": {}}
    for region in ("above", "below"):
        n = max(counts[region], 1)
        med = float(np.median(np.concatenate(ratios[region]))) if ratios[region] else float("nan")
        result["regions"][region] = {"pixels": counts[region], "median_pred_over_true_depth": med,
                                     **{f"error_{v}": sums[region][v] / n for v in variants}}
        errs = "  ".join(f"{v} {sums[region][v] / n:.4f}" for v in variants)
        print(f"{region} the horizon: {counts[region]} px, median pred/true depth {med:.2f}; "
              f"mean photometric error: {errs}")
    if args.out:
        args.out.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
