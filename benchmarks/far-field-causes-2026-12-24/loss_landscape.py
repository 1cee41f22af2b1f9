"""The training loss around the exact disparity: which of four candidate causes can move the far field's minimum.

For frames of held-out synthetic drives (raw layout with exact depth PNGs) this takes the exact left
disparity d* = f_x b / (Z W) and adds a uniform offset delta (pixels at the frame's width) to the pixels
of one true-disparity bin (2-3, 4-6, 6-10, >10 px), optionally only those within 10% of the width of
the left or right border or only the interior ones, and evaluates the project's training objective
(``undemon.losses.UndemonLoss`` with the weights ``undemon.train.trainer.loss_weights`` builds from the
default ``TrainConfig``) at scale 0, stereo only:

- the LR-consistency term is switched off and no poses are given (no temporal term): there is no exact
  right disparity (the data has left depth only). The right disparity is held fixed (the exact left
  map, unperturbed), so the right image's appearance and smoothness terms are constants and every
  change of the loss with delta comes from the left stream;
- pixels without exact depth (sky at infinity, or beyond the 255 m the PNGs store) are kept at the
  head's floor DISP_MIN (1e-5 of the width, 0.005 px: the exact value for the sky) in every
  evaluation and are never offset; they are left out of every pixel count. The 3-4 px band and the
  0-2 px band are kept exact too (not offset).

A loss change is reported per offset pixel: (L(delta) - L(0)) * H * W / n, pooled over the frames
(sum of the changes over the sum of n). Per bin and region it prints the delta minimising the
appearance (spatial) term, the same with the smoothness term at the training weight (and at 10x), a
parabola's vertex around each grid minimum, the curvature of the appearance term near its minimum,
the width of its minimum (the delta span where P stays within --rise, 0.005, of its minimum), the linearised shift -S'(0) / P''(0) that the smoothness slope would cause, and per-frame
minima. It also prints (b): the sigmoid head's d disparity / d logit at each bin's disparities,
relative to a near-field disparity (no data needed). Raw per-evaluation values go to a TSV.

    python loss_landscape.py [--root /work/data512/heldout] [--frames 10,50,90,130] [--deltas=-1.5,1.5,0.25]
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import math
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from undemon.data.snippets import read_rgb
from undemon.eval.depth_data import raw_depth_samples, read_depth_split
from undemon.geometry.disparity import depth_to_disparity
from undemon.losses import UndemonLoss, appearance_map
from undemon.losses.spatial import stereo_pairs
from undemon.nets.disp_net import DISP_MAX, DISP_MIN
from undemon.preprocess import to_chw_unit
from undemon.train.config import TrainConfig
from undemon.train.trainer import loss_weights

BINS = ((2.0, 3.0), (4.0, 6.0), (6.0, 10.0), (10.0, math.inf))
REGIONS = ("all", "left10", "right10", "interior")
BORDER = 0.10  # share of the width at each side
MIN_PIXELS = 100  # a (frame, bin, region) with fewer offset pixels is skipped


def _bin_name(lo: float, hi: float) -> str:
    return f">{lo:g}" if math.isinf(hi) else f"{lo:g}-{hi:g}"


def _cpu_model() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
    except OSError:
        return platform.processor() or "unknown"
    for line in out.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return "unknown"


def _git_head() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False)
    except OSError:
        return "unknown"
    return out.stdout.strip() or "unknown"


def head_sensitivity(width: int, near_px: float) -> list[str]:
    """(b): d = DISP_MAX sigmoid(z) (clamped at DISP_MIN); dd/dz = d (1 - d / DISP_MAX), in pixels."""
    def slope(px: float) -> float:
        d = px / width
        return width * d * (1.0 - d / DISP_MAX) if d > DISP_MIN else 0.0

    lines = [f"(b) sigmoid head: d = {DISP_MAX} * sigmoid(z), floor {DISP_MIN} ({DISP_MIN * width:.4f} px at {width} "
             f"wide; the floor is active only below that); d(disparity px)/d(logit) = d_px (1 - d_px / "
             f"{DISP_MAX * width:g}); logit z = log(p / (1 - p)), p = d / {DISP_MAX}",
             f"  reference near-field disparity {near_px:g} px: slope {slope(near_px):.3f} px per logit unit",
             "  disparity_px  logit     slope_px_per_logit  slope/ref  logit_change_for_+0.5px  for_+0.9px"]
    for px in (2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 20.0, 40.0, 80.0):
        p = px / width / DISP_MAX
        z = math.log(p / (1.0 - p))
        def dz(extra: float, px0: float = px, z0: float = z) -> float:
            p1 = (px0 + extra) / width / DISP_MAX
            return math.log(p1 / (1.0 - p1)) - z0
        lines.append(f"  {px:12.1f}  {z:+7.3f}  {slope(px):18.3f}  {slope(px) / slope(near_px):9.3f}  "
                     f"{dz(0.5):23.4f}  {dz(0.9):10.4f}")
    return lines


def _parabola_vertex(xs: np.ndarray, ys: np.ndarray, i: int) -> float:
    """Vertex of the parabola through the grid minimum i and its two neighbours (the grid point at an end)."""
    if i == 0 or i == len(xs) - 1:
        return float(xs[i])
    y0, y1, y2 = ys[i - 1], ys[i], ys[i + 1]
    den = y0 - 2.0 * y1 + y2
    if den <= 0:
        return float(xs[i])
    h = xs[i + 1] - xs[i]
    return float(xs[i] + 0.5 * h * (y0 - y2) / den)


def _curvature(xs: np.ndarray, ys: np.ndarray, centre: float, half: float = 0.5) -> float:
    """2a of the least-squares parabola over |x - centre| <= half (second derivative, per px^2)."""
    sel = np.abs(xs - centre) <= half + 1e-9
    if sel.sum() < 3:
        return float("nan")
    return float(2.0 * np.polyfit(xs[sel], ys[sel], 2)[0])


def _width(xs: np.ndarray, ys: np.ndarray, rise: float) -> float:
    """Span of the grid (px, linearly interpolated) where y rises less than ``rise`` above its minimum."""
    level = float(ys.min()) + rise
    fine = np.linspace(xs[0], xs[-1], 1201)
    yf = np.interp(fine, xs, ys)
    inside = fine[yf < level]
    return float(inside.max() - inside.min()) if inside.size else float("nan")


class RawOutput:
    """A probe's two raw files, ``PREFIX-STAMP.txt`` and ``.tsv`` in ``out`` (``stamp``: now, UTC,
    when None), refused when either exists (raw outputs are never overwritten), and the lines said
    so far (``say`` prints each as it comes)."""

    def __init__(self, out: Path, prefix: str, stamp: str | None) -> None:
        stamp = stamp or dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d-%H%M")
        self.txt, self.tsv = out / f"{prefix}-{stamp}.txt", out / f"{prefix}-{stamp}.tsv"
        if self.txt.exists() or self.tsv.exists():
            raise SystemExit(f"{self.txt} or {self.tsv} exists: raw outputs are never overwritten")
        self.lines: list[str] = []

    def say(self, s: str = "") -> None:
        print(s, flush=True)
        self.lines.append(s)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, default=Path("/work/data512/heldout"))
    ap.add_argument("--split", type=Path, default=None, help="default ROOT/eval_frames.txt")
    ap.add_argument("--frames", default="10,50,90,130", help="frame numbers taken from every drive of the split")
    ap.add_argument("--deltas", default="-1.5,1.5,0.25", help="first,last,step in pixels at the frame's width")
    ap.add_argument("--bins", default="2-3,4-6,6-10,>10", help="the bins (of BINS) to offset, by name")
    ap.add_argument("--rise", type=float, default=0.005,
                    help="the width of a minimum: the delta span where P is within this of its minimum")
    ap.add_argument("--near-px", type=float, default=20.0, help="(b)'s near-field reference disparity")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    ap.add_argument("--stamp", default=None, help="file-name stamp; default: now, UTC, %%Y-%%m-%%d-%%H%%M")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)

    raw = RawOutput(args.out, "landscape", args.stamp)
    txt_path, tsv_path, lines, say = raw.txt, raw.tsv, raw.lines, raw.say

    bins = [b for b in BINS if _bin_name(*b) in args.bins.split(",")]
    if not bins:
        raise SystemExit(f"--bins: none of {args.bins!r} is one of {', '.join(_bin_name(*b) for b in BINS)}")
    lo, hi, step = (float(v) for v in args.deltas.split(","))
    deltas = np.round(np.arange(lo, hi + step / 2, step), 6)
    i0 = int(np.argmin(np.abs(deltas)))
    if abs(deltas[i0]) > 1e-9:
        raise SystemExit("the delta grid must contain 0")

    cfg = TrainConfig()
    weights = dataclasses.replace(loss_weights(cfg), num_scales=1, use_lr_consistency=False)
    loss = UndemonLoss(weights)
    split = args.split or args.root / "eval_frames.txt"
    _, entries = read_depth_split(split)
    wanted = {int(f) for f in args.frames.split(",")}
    entries = [e for e in entries if int(e.frame) in wanted]

    say(f"command: python {' '.join([sys.argv[0], *sys.argv[1:]])}")
    say(f"machine: {_cpu_model()}; torch {torch.__version__}, 1 thread; git HEAD {_git_head()}; "
        f"UTC {dt.datetime.now(dt.timezone.utc):%Y-%m-%d %H:%M}")
    say(f"data: {args.root}, split {split}, frames {sorted(wanted)} of every drive: {len(entries)} frames")
    say(f"loss: UndemonLoss, scale 0 only, stereo (no poses), LR consistency off; weights from TrainConfig(): "
        f"spatial {weights.spatial}, smoothness {weights.smoothness} (scale 0), charbonnier alpha "
        f"{weights.charbonnier_alpha} eps {weights.charbonnier_eps}, ssim alpha {weights.ssim_alpha}, "
        f"smooth_charbonnier {weights.smooth_charbonnier}")
    say("sky / no exact depth: held at DISP_MIN, never offset, not counted; right disparity fixed (constant terms)")
    say(f"bins offset (true px): {', '.join(_bin_name(*b) for b in bins)}; regions {', '.join(REGIONS)} "
        f"(left10 / right10: columns within {BORDER:.0%} of the width of that border)")
    say(f"deltas (px): {', '.join(f'{d:+g}' for d in deltas)}")
    say()
    for s in head_sensitivity(cfg.width, args.near_px):
        say(s)
    say()

    rows: list[tuple] = []  # frame, bin, region, delta, n, spatial, smooth, total, hw
    level: dict[tuple[str, str], list[float]] = {}  # appearance per pixel at delta 0: sum, n
    outside: dict[tuple[str, str], list[float]] = {}  # share of the region's bin pixels sampled outside at +max
    t0 = time.time()
    for s in raw_depth_samples(args.root, entries, "png"):
        rgb_l = read_rgb(s.image)
        right_path = Path(str(s.image).replace("image_02", "image_03"))
        rgb_r = read_rgb(right_path)
        if s.gt_depth.shape != (cfg.height, cfg.width) or rgb_l.shape[:2] != s.gt_depth.shape:
            raise SystemExit(f"{s.name}: depth {s.gt_depth.shape} / image {rgb_l.shape[:2]} are not the training "
                             f"size {cfg.height}x{cfg.width}; this probe needs them equal")
        h, w = s.gt_depth.shape
        left = torch.from_numpy(to_chw_unit(rgb_l, h, w))[None]
        right = torch.from_numpy(to_chw_unit(rgb_r, h, w))[None]
        depth = torch.from_numpy(s.gt_depth)
        valid = depth > 0
        exact = depth_to_disparity(depth.clamp(min=1e-3)[None, None], s.fx, s.baseline, w)[0, 0]
        exact = torch.where(valid, exact, torch.full_like(exact, DISP_MIN)).clamp(DISP_MIN, DISP_MAX)
        true_px = exact * w
        cols = torch.arange(w)[None, :].expand(h, w)
        region_masks = {"all": torch.ones(h, w, dtype=torch.bool), "left10": cols < BORDER * w,
                        "right10": cols >= (1.0 - BORDER) * w}
        region_masks["interior"] = ~(region_masks["left10"] | region_masks["right10"])
        batch = {"left": left[:, None], "right": right[:, None],
                 "K": torch.tensor([[[s.fx, 0.0, w / 2.0], [0.0, s.fx, h / 2.0], [0.0, 0.0, 1.0]]]),
                 "baseline": torch.tensor([s.baseline])}
        d_r = exact[None, None]
        with torch.no_grad():
            ap0 = appearance_map(stereo_pairs(left, right, exact[None, None], d_r)[0][0], left,
                                 weights.ssim_alpha, weights.charbonnier_alpha, weights.charbonnier_eps)[0, 0]
        frame_name = s.name.split("/")[-1].replace(" ", ":")
        for blo, bhi in bins:
            in_bin = valid & (true_px >= blo) & (true_px < bhi)
            bname = _bin_name(blo, bhi)
            for region in REGIONS:
                mask = in_bin & region_masks[region]
                n = int(mask.sum())
                if n < MIN_PIXELS:
                    continue
                lv = level.setdefault((bname, region), [0.0, 0.0])
                lv[0] += float(ap0[mask].sum())
                lv[1] += n
                ot = outside.setdefault((bname, region), [0.0, 0.0])
                ot[0] += float(((cols - (true_px + deltas[-1])) < 0)[mask].sum())
                ot[1] += n
                m = mask.to(exact.dtype)
                for delta in deltas:
                    d_l = (exact + m * float(delta) / w).clamp(DISP_MIN, DISP_MAX)[None, None]
                    with torch.no_grad():
                        _, parts = loss([torch.cat([d_l, d_r], dim=1)], batch, None)
                    rows.append((frame_name, bname, region, float(delta), n, float(parts["spatial"]),
                                 float(parts["smooth"]), float(parts["total"]), h * w))
        print(f"  {s.name}: done ({time.time() - t0:.0f} s)", file=sys.stderr, flush=True)

    args.out.mkdir(parents=True, exist_ok=True)
    with tsv_path.open("x", encoding="utf-8") as f:
        f.write("frame\tbin_px\tregion\tdelta_px\tn_offset_pixels\tspatial\tsmooth_weighted\ttotal\tHW\n")
        for r in rows:
            f.write("\t".join([r[0], r[1], r[2], f"{r[3]:+.3f}", str(r[4]), f"{r[5]:.9e}", f"{r[6]:.9e}",
                               f"{r[7]:.9e}", str(r[8])]) + "\n")

    say(f"{len(rows)} loss evaluations in {time.time() - t0:.0f} s; raw values: {tsv_path.name}")
    say("per offset pixel, pooled over the frames: P(delta) = appearance (spatial) change, S = weighted smoothness "
        "change (training weight)")
    say("columns: bin (true px), region, frames, pixels, P level at 0 (mean appearance error per pixel), "
        "argmin P (grid / vertex), argmin P+S (grid / vertex), argmin P+10S (grid / vertex), P'' near the "
        f"minimum (per px^2), width of P's minimum (px: the span where P < min P + {args.rise:g}), S'(0) (per px), "
        "linearised shift -S'(0)/P''(0) (px), per-frame argmin P: median [min, max], share of pixels sampled outside the image at the largest delta")
    header = (f"{'bin':>5} {'region':>8} {'fr':>3} {'pixels':>7} {'P(0)':>7} {'minP':>12} {'minP+S':>12} "
              f"{'minP+10S':>12} {'P_curv':>8} {'width':>6} {'S_slope':>9} {'shift':>8} {'per-frame minP':>22} "
              f"{'outside':>7}")
    say(header)
    for blo, bhi in bins:
        bname = _bin_name(blo, bhi)
        for region in REGIONS:
            sel = [r for r in rows if r[1] == bname and r[2] == region]
            if not sel:
                continue
            frames = sorted({r[0] for r in sel})
            P = np.zeros(len(deltas))
            S = np.zeros(len(deltas))
            n_total = 0
            per_frame_min = []
            for fr in frames:
                fr_rows = sorted((r for r in sel if r[0] == fr), key=lambda r: r[3])
                sp = np.array([r[5] for r in fr_rows]) * fr_rows[0][8]
                sm = np.array([r[6] for r in fr_rows]) * fr_rows[0][8]
                P += sp - sp[i0]
                S += sm - sm[i0]
                n_total += fr_rows[0][4]
                per_frame_min.append(deltas[int(np.argmin(sp))])
            P /= n_total
            S /= n_total
            out = []
            for curve in (P, P + S, P + 10.0 * S):
                i = int(np.argmin(curve))
                out.append(f"{deltas[i]:+.2f}/{_parabola_vertex(deltas, curve, i):+.2f}")
            ip = int(np.argmin(P))
            curv = _curvature(deltas, P, float(deltas[ip]))
            curv0 = _curvature(deltas, P, 0.0)
            s_slope = float((S[i0 + 1] - S[i0 - 1]) / (deltas[i0 + 1] - deltas[i0 - 1]))
            shift = -s_slope / curv0 if curv0 > 0 else float("nan")
            pf = np.array(per_frame_min)
            lv = level[(bname, region)]
            ot = outside[(bname, region)]
            say(f"{bname:>5} {region:>8} {len(frames):3d} {n_total:7d} {lv[0] / lv[1]:7.4f} {out[0]:>12} {out[1]:>12} "
                f"{out[2]:>12} {curv:8.4f} {_width(deltas, P, args.rise):6.2f} {s_slope:+9.2e} {shift:+8.4f} "
                f"{np.median(pf):+6.2f} [{pf.min():+.2f}, {pf.max():+.2f}]  {ot[0] / ot[1]:7.4f}")
    say()
    say("curves (per offset pixel, pooled; region all): delta  " + "  ".join(_bin_name(*b) + ":P,S" for b in bins))
    curves = {}
    for blo, bhi in bins:
        bname = _bin_name(blo, bhi)
        sel = [r for r in rows if r[1] == bname and r[2] == "all"]
        frames = sorted({r[0] for r in sel})
        P = np.zeros(len(deltas))
        S = np.zeros(len(deltas))
        n_total = 0
        for fr in frames:
            fr_rows = sorted((r for r in sel if r[0] == fr), key=lambda r: r[3])
            P += (np.array([r[5] for r in fr_rows]) - fr_rows[i0][5]) * fr_rows[0][8]
            S += (np.array([r[6] for r in fr_rows]) - fr_rows[i0][6]) * fr_rows[0][8]
            n_total += fr_rows[0][4]
        curves[bname] = (P / max(n_total, 1), S / max(n_total, 1))
    for k, delta in enumerate(deltas):
        say(f"  {delta:+5.2f}  " + "  ".join(f"{curves[b][0][k]:+.5f},{curves[b][1][k]:+.2e}" for b in curves))
    with txt_path.open("x", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {txt_path} and {tsv_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
