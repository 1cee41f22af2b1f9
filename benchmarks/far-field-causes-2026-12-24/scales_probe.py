"""The stereo loss around the exact disparity at every scale of the pyramid, with the LR term, and at the borders.

Extends loss_landscape.py (beside it; its helpers are imported from it) in three ways:

1. Scales. For each scale s = 0..3 of the objective as ``undemon.losses.UndemonLoss._scale_terms``
   computes it: per-scale (the default, ``--per-scale-loss``): the images resized to (H/2^s, W/2^s)
   with the loss's own ``_resize`` (area interpolation) and reconstructed there with the scale's
   disparity (a fraction of width); and full-res (``--full-res-loss``, ``LossWeights.full_resolution``):
   the scale's disparity bilinearly upsampled to H x W (``F.interpolate``, align_corners False, as the
   loss does) and reconstructed at the input size. The scale's "exact" disparity is the exact full-
   resolution map downsampled to the scale (``--disp-down``: area, i.e. the block mean, by default;
   bilinear as an alternative); the true-disparity bins are taken on that map (px at the input width),
   and only scale pixels whose whole block has exact depth are binned and offset. A uniform offset
   delta (px at the input width, i.e. delta / W as a fraction of width, delta / 2^s pixels at scale s)
   is added to one bin's pixels of the scale's left map.
2. Left-right consistency. The right disparity is held at its exact value: the data has no right
   depth, so the right camera's depth is re-traced from the generator's scene (``make_sequence`` with
   the seed, preset and size in ROOT/synth.json, ``trace`` from ``right_pose``); the same trace of the
   left camera is checked against the depth PNG of every frame (the run stops if they differ by more
   than --trace-tol metres or in which pixels are sky). The LR term (weight from TrainConfig) is
   evaluated per scale on the two maps (in full-res mode on the upsampled ones, as the loss does).
3. Borders. The change of the loss is split by the column of each changed pixel (its own image's
   column for both LR terms): left10 / right10 (within 10% of the width of that border), interior;
   "all" is their sum. A bin is offset as a whole and its change is split, not offset per region.

The appearance change is computed from ``appearance_map`` of ``stereo_pairs``' left reconstruction
(the right one does not depend on the left disparity: a constant); the smoothness change from
``smoothness_loss`` of the left map at the weight smoothness / 2^s (region "all" only). The first frame
checks the per-pixel sums against ``UndemonLoss`` itself (default weights, 4 scales, both modes).
Changes are per offset pixel at scale s (= per full-resolution pixel of the area they cover):
(L(delta) - L(0)) * H_s W_s / n_s, pooled over frames (sum of changes / sum of n_s).

    python scales_probe.py [--frames 10,50,90,130 | --frames all] [--scales 0,1,2,3] [--modes per-scale,full-res]
        [--bins 2-3,4-6,6-10] [--deltas=-0.5,1.5,0.1] [--no-lr] [--time-budget SECONDS]
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, str(Path(__file__).resolve().parent))
from loss_landscape import (
    BINS,
    BORDER,
    RawOutput,
    _bin_name,
    _cpu_model,
    _curvature,
    _git_head,
    _parabola_vertex,
    _width,
)

from undemon.data.snippets import read_rgb
from undemon.data.synth.writer import MAX_STORED_DEPTH_M  # the writer stores depth 0 (none) beyond it
from undemon.eval.depth_data import raw_depth_samples, read_depth_split
from undemon.geometry.disparity import depth_to_disparity
from undemon.geometry.warp import reconstruct_left, reconstruct_right
from undemon.losses import UndemonLoss, appearance_map
from undemon.losses.charbonnier import charbonnier
from undemon.losses.smoothness import smoothness_loss
from undemon.losses.spatial import lr_consistency_loss, stereo_pairs
from undemon.losses.undemon_loss import _resize  # the loss's own image resize
from undemon.nets.disp_net import DISP_MAX, DISP_MIN
from undemon.preprocess import to_chw_unit
from undemon.train.config import TrainConfig
from undemon.train.trainer import loss_weights

REGIONS = ("all", "interior", "left10", "right10")
MIN_PIXELS = 100  # a (frame, mode, scale, bin) with fewer full-resolution-equivalent offset pixels is skipped


def _right_depth_source(root: Path, tol: float) -> tuple[dict, callable]:
    """(synth settings, fn(folder, frame, png_depth) -> (exact right depth [H, W] float32, inf = sky; max |left trace - PNG| m))."""
    from undemon.data.synth import make_sequence
    from undemon.data.synth.render import right_pose
    from undemon.data.synth.trace import trace

    info = json.loads((root / "synth.json").read_text())
    cache: dict[int, object] = {}

    def right_depth(folder: str, frame: int, png: np.ndarray) -> tuple[np.ndarray, float]:
        k = int(folder.split("_drive_")[1].split("_")[0])
        if k not in cache:  # every drive kept: the spread order alternates drives
            cache[k] = make_sequence(int(info["seed"]), k, int(info["frames"]), int(info["height"]),
                                     int(info["width"]), preset=str(info["preset"]),
                                     photos=bool(info.get("photo_textures")))
        seq = cache[k]
        pose = seq.trajectory.poses[frame]
        scene = seq.scene.at_frame(frame)
        cam = seq.camera
        xs = np.arange(cam.width, dtype=np.float64)
        ys = np.arange(cam.height, dtype=np.float64)
        left = trace(scene, pose, cam.fx, cam.fy, cam.cx, cam.cy, xs, ys).depth
        sky_png, sky_trace = png <= 0, ~(np.isfinite(left) & (left <= MAX_STORED_DEPTH_M))
        err = np.abs(left - png)[~sky_png & ~sky_trace]
        if (sky_png != sky_trace).any() or (err.size and err.max() > tol):
            raise SystemExit(f"{folder} {frame}: the re-traced left depth does not match the PNG "
                             f"(sky differs at {(sky_png != sky_trace).sum()} px, max |error| "
                             f"{err.max() if err.size else 0:.4f} m): no exact right depth")
        right = trace(scene, right_pose(pose, seq.baseline_m), cam.fx, cam.fy, cam.cx, cam.cy, xs, ys).depth
        return right.astype(np.float32), float(err.max() if err.size else 0.0)

    return info, right_depth


def _exact_disp(depth: torch.Tensor, fx: float, baseline: float, w: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(disparity [H, W] fraction of width, valid mask): the PNG's rule; no depth (sky) -> DISP_MIN."""
    valid = depth > 0
    d = depth_to_disparity(depth.clamp(min=1e-3)[None, None], fx, baseline, w)[0, 0]
    d = torch.where(valid, d, torch.full_like(d, DISP_MIN)).clamp(DISP_MIN, DISP_MAX)
    return d, valid


def _down(d: torch.Tensor, size: tuple[int, int], how: str) -> torch.Tensor:
    """[1, 1, H, W] -> [1, 1, *size] (identity at the same size)."""
    if tuple(d.shape[-2:]) == size:
        return d
    if how == "area":
        return F.interpolate(d, size=size, mode="area")
    return F.interpolate(d, size=size, mode="bilinear", align_corners=False)


def _lr_maps(d_l: torch.Tensor, d_r: torch.Tensor, a: float, eps: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-pixel terms of lr_consistency_loss (its mean(left) + mean(right))."""
    return (charbonnier((d_l - reconstruct_left(d_r, d_l)).abs(), a, eps),
            charbonnier((d_r - reconstruct_right(d_l, d_r)).abs(), a, eps))


def _evaluate(dl: torch.Tensor, dr: torch.Tensor, up: bool, s: int, full: tuple[int, int], tgt_l: torch.Tensor,
              tgt_r: torch.Tensor, ls_img: torch.Tensor, weights: object, use_lr: bool) -> tuple:
    """(appearance map of the left reconstruction, weighted LR map (left + right terms), weighted smoothness)
    of a left scale map dl against the fixed right map dr, as UndemonLoss._scale_terms computes them."""
    sm = weights.smoothness / 2 ** s * float(smoothness_loss(dl, ls_img))
    if up:
        dl = F.interpolate(dl, size=full, mode="bilinear", align_corners=False)
        dr = F.interpolate(dr, size=full, mode="bilinear", align_corners=False)
    rec = reconstruct_left(tgt_r, dl)
    pmap = appearance_map(rec, tgt_l, weights.ssim_alpha, weights.charbonnier_alpha, weights.charbonnier_eps)
    if use_lr:
        a, b = _lr_maps(dl, dr, weights.charbonnier_alpha, weights.charbonnier_eps)
        lrmap = weights.lr_consistency * (a + b)
    else:
        lrmap = torch.zeros_like(pmap)
    return pmap, lrmap, sm


def _col_sums(m: torch.Tensor, region_cols: dict[str, torch.Tensor]) -> dict[str, float]:
    """Sums of a [1, 1, h, w] map over the columns of each region (all = their sum)."""
    col = m[0, 0].double().sum(0)
    out = {r: float(col[c].sum()) for r, c in region_cols.items()}
    out["all"] = float(col.sum())
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, default=Path("/work/data512/heldout"))
    ap.add_argument("--split", type=Path, default=None, help="default ROOT/eval_frames.txt")
    ap.add_argument("--frames", default="10,50,90,130", help="frame numbers of every drive, or 'all'")
    ap.add_argument("--frame-order", default="spread", choices=("spread", "split"),
                    help="with --time-budget: spread = every 8th frame first, then the ones between")
    ap.add_argument("--scales", default="0,1,2,3")
    ap.add_argument("--modes", default="per-scale,full-res")
    ap.add_argument("--disp-down", default="area", choices=("area", "bilinear"))
    ap.add_argument("--bins", default="2-3,4-6,6-10")
    ap.add_argument("--deltas", default="-0.5,1.5,0.1", help="first,last,step in px at the input width")
    ap.add_argument("--need-border", action="store_true",
                    help="evaluate a (frame, bin) only where a border band (left10 or right10) has MIN_PIXELS of it")
    ap.add_argument("--no-lr", action="store_true", help="no exact right depth, no LR term (faster)")
    ap.add_argument("--trace-tol", type=float, default=0.01, help="metres: re-traced left depth vs the PNG")
    ap.add_argument("--rise", type=float, default=0.005)
    ap.add_argument("--time-budget", type=float, default=0.0, help="seconds; stop taking frames after it (0: none)")
    ap.add_argument("--bootstrap", type=int, default=2000, help="resamples of the frames for the argmin's interval")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    ap.add_argument("--stamp", default=None, help="file-name stamp; default: now, UTC, %%Y-%%m-%%d-%%H%%M")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)

    raw = RawOutput(args.out, "scales", args.stamp)
    txt_path, tsv_path, lines, say = raw.txt, raw.tsv, raw.lines, raw.say

    bins = [b for b in BINS if _bin_name(*b) in args.bins.split(",")]
    scales = [int(s) for s in args.scales.split(",")]
    modes = args.modes.split(",")
    if not bins or any(m not in ("per-scale", "full-res") for m in modes) or any(not 0 <= s <= 3 for s in scales):
        raise SystemExit("--bins / --modes / --scales: unknown value")
    lo, hi, step = (float(v) for v in args.deltas.split(","))
    deltas = np.round(np.arange(lo, hi + step / 2, step), 6)
    i0 = int(np.argmin(np.abs(deltas)))
    if abs(deltas[i0]) > 1e-9:
        raise SystemExit("the delta grid must contain 0")
    # scale 0 is the same computation in both modes: run it once, as per-scale
    combos = [(m, s) for m in modes for s in scales if not (m == "full-res" and s == 0 and "per-scale" in modes
                                                             and 0 in scales)]

    cfg = TrainConfig()
    weights = loss_weights(cfg)
    use_lr = not args.no_lr
    split = args.split or args.root / "eval_frames.txt"
    _, entries = read_depth_split(split)
    if args.frames != "all":
        wanted = {int(f) for f in args.frames.split(",")}
        entries = [e for e in entries if int(e.frame) in wanted]
    if args.frame_order == "spread":
        entries = sorted(entries, key=lambda e: (int(e.frame) % 8, int(e.frame), str(e.folder)))

    say(f"command: python {' '.join([sys.argv[0], *sys.argv[1:]])}")
    say(f"machine: {_cpu_model()}; torch {torch.__version__}, 1 thread; git HEAD {_git_head()}; "
        f"UTC {dt.datetime.now(dt.timezone.utc):%Y-%m-%d %H:%M}")
    say(f"data: {args.root}, split {split}, frames {args.frames} of every drive: {len(entries)} frames listed"
        + (f", taken in '{args.frame_order}' order until {args.time_budget:g} s" if args.time_budget else ""))
    say(f"loss terms: UndemonLoss._scale_terms' left stream; weights from TrainConfig(): spatial {weights.spatial}, "
        f"smoothness {weights.smoothness}/2^s, lr {weights.lr_consistency} (use_lr_consistency "
        f"{weights.use_lr_consistency}; here {'on' if use_lr else 'off'}), charbonnier {weights.charbonnier_alpha}/"
        f"{weights.charbonnier_eps}, ssim {weights.ssim_alpha}; trainer default full_res_loss {cfg.full_res_loss}")
    say(f"modes {modes}, scales {scales}; scale disparity = exact map downsampled by '{args.disp_down}'; bins "
        f"{', '.join(_bin_name(*b) for b in bins)} (on the scale's map, px at {cfg.width}); regions {REGIONS} "
        f"(border bands {BORDER:.0%} of the width at the scale)")
    say(f"deltas (px at {cfg.width}): {', '.join(f'{d:+g}' for d in deltas)}")

    right_depth = None
    if use_lr:
        info, right_depth = _right_depth_source(args.root, args.trace_tol)
        say(f"right disparity: exact, from the right camera re-traced (make_sequence(seed {info['seed']}, drive k, "
            f"{info['frames']} frames, {info['height']}x{info['width']}, preset {info['preset']}); the left trace is "
            f"checked against each depth PNG, tol {args.trace_tol} m); no depth (sky, or beyond the PNG's "
            f"{MAX_STORED_DEPTH_M:g} m) -> DISP_MIN, as on the left")
    else:
        say("right disparity: the exact LEFT map (no LR term; the right stream's terms are constants)")
    say()

    # rows: frame, mode, scale, bin, region, delta, n (scale px), P change sum, LR change sum, S change (scalar), HsWs
    rows: list[tuple] = []
    checked = False
    t0 = time.time()
    n_frames = 0
    trace_err = 0.0
    for smp in raw_depth_samples(args.root, entries, "png"):
        if args.time_budget and time.time() - t0 > args.time_budget:
            say(f"time budget reached after {n_frames} frames")
            break
        rgb_l = read_rgb(smp.image)
        rgb_r = read_rgb(Path(str(smp.image).replace("image_02", "image_03")))
        h, w = smp.gt_depth.shape
        if (h, w) != (cfg.height, cfg.width) or rgb_l.shape[:2] != (h, w):
            raise SystemExit(f"{smp.name}: not the training size {cfg.height}x{cfg.width}")
        left = torch.from_numpy(to_chw_unit(rgb_l, h, w))[None]
        right = torch.from_numpy(to_chw_unit(rgb_r, h, w))[None]
        exact_l, valid_l = _exact_disp(torch.from_numpy(smp.gt_depth), smp.fx, smp.baseline, w)
        if right_depth is not None:
            folder, frame = smp.name.split(" ")[0], int(smp.name.split(" ")[1])
            zr, err = right_depth(folder, frame, smp.gt_depth)
            trace_err = max(trace_err, err)
            zr = np.where(np.isfinite(zr) & (zr <= MAX_STORED_DEPTH_M), zr, 0.0).astype(np.float32)  # as the PNG
            exact_r, _ = _exact_disp(torch.from_numpy(zr), smp.fx, smp.baseline, w)
        else:
            exact_r = exact_l
        L5, R5 = left[:, None], right[:, None]
        frame_name = smp.name.split("/")[-1].replace(" ", ":")
        full_l, full_r = exact_l[None, None], exact_r[None, None]
        vfull = valid_l[None, None].to(full_l.dtype)

        if not checked:  # the per-pixel sums against UndemonLoss itself (4 scales, default weights)
            blo, bhi = max(bins, key=lambda b: int((valid_l & (exact_l * w >= b[0]) & (exact_l * w < b[1])).sum()))
            pyr, offs = [], []
            for s in range(4):
                size = (h >> s, w >> s)
                dl, dr = _down(full_l, size, args.disp_down), _down(full_r, size, args.disp_down)
                m = ((_down(vfull, size, "area") > 1 - 1e-6) & (dl * w >= blo) & (dl * w < bhi)).to(dl.dtype)
                offs.append(m)
                pyr.append((dl, dr))
            batch = {"left": L5, "right": R5, "K": torch.eye(3)[None], "baseline": torch.tensor([smp.baseline])}
            for full_res in (False, True):
                lw = dataclasses.replace(weights, full_resolution=full_res, use_lr_consistency=True)
                loss = UndemonLoss(lw)
                for delta in (0.0, 0.7):
                    pyramid = [torch.cat([(dl + m * delta / w).clamp(DISP_MIN, DISP_MAX), dr], 1)
                               for (dl, dr), m in zip(pyr, offs)]
                    with torch.no_grad():
                        _, parts = loss(pyramid, batch, None)
                        sp = lr = sm = 0.0
                        for s, d in enumerate(pyramid):
                            ls, rs = _resize(L5, d.shape[-2:])[:, 0], _resize(R5, d.shape[-2:])[:, 0]
                            sm += lw.smoothness / 2 ** s * (smoothness_loss(d[:, :1], ls) + smoothness_loss(d[:, 1:], rs))
                            if full_res and s:
                                d = F.interpolate(d, size=(h, w), mode="bilinear", align_corners=False)
                                ls, rs = left, right
                            pr = stereo_pairs(ls, rs, d[:, :1], d[:, 1:])
                            sp += float(sum(appearance_map(p, t, lw.ssim_alpha, lw.charbonnier_alpha,
                                                           lw.charbonnier_eps).mean() for p, t, _ in pr))
                            a, b = _lr_maps(d[:, :1], d[:, 1:], lw.charbonnier_alpha, lw.charbonnier_eps)
                            lr += float(a.mean() + b.mean())
                            assert abs(float(lr_consistency_loss(d[:, :1], d[:, 1:], lw.charbonnier_alpha,
                                                                 lw.charbonnier_eps)) - float(a.mean() + b.mean())) < 1e-6
                    say(f"check vs UndemonLoss ({smp.name}, full_res {full_res}, bin {_bin_name(blo, bhi)} "
                        f"+{delta} px at all 4 scales): spatial {float(parts['spatial']):.7f} vs {sp:.7f}, "
                        f"left_right {float(parts['left_right']):.7f} vs {lr:.7f}, smooth "
                        f"{float(parts['smooth']):.3e} vs {float(sm):.3e}")
            checked = True

        for mode, s in combos:
            size = (h >> s, w >> s)
            hs, ws = size
            dl0, dr = _down(full_l, size, args.disp_down), _down(full_r, size, args.disp_down)
            vs = _down(vfull, size, "area") > 1 - 1e-6
            ls_img, rs_img = _resize(L5, size)[:, 0], _resize(R5, size)[:, 0]
            up = mode == "full-res" and s > 0
            tgt_l, tgt_r = (left, right) if up else (ls_img, rs_img)
            ow = w if up else ws  # width of the grid the change is measured on
            region_cols = {"left10": torch.arange(ow) < BORDER * ow, "right10": torch.arange(ow) >= (1 - BORDER) * ow}
            region_cols["interior"] = ~(region_cols["left10"] | region_cols["right10"])
            scols = torch.arange(ws)
            n_region_masks = {"left10": scols < BORDER * ws, "right10": scols >= (1 - BORDER) * ws}
            n_region_masks["interior"] = ~(n_region_masks["left10"] | n_region_masks["right10"])

            def evaluate(dl: torch.Tensor, a: tuple = (dr, up, s, (h, w), tgt_l, tgt_r, ls_img)) -> tuple:
                return _evaluate(dl, *a, weights, use_lr)

            with torch.no_grad():
                p0, lr0, s0 = evaluate(dl0)
                for blo, bhi in bins:
                    m = vs & (dl0 * w >= blo) & (dl0 * w < bhi)
                    ns = {r: int(m[0, 0][:, c].sum()) for r, c in n_region_masks.items()}
                    ns["all"] = int(m.sum())
                    if ns["all"] * 4 ** s < MIN_PIXELS:
                        continue
                    if args.need_border and max(ns["left10"], ns["right10"]) * 4 ** s < MIN_PIXELS:
                        continue
                    bname = _bin_name(blo, bhi)
                    mf = m.to(dl0.dtype)
                    for delta in deltas:
                        dl = (dl0 + mf * float(delta) / w).clamp(DISP_MIN, DISP_MAX)
                        pm, lm, sm = evaluate(dl)
                        pc, lc = _col_sums(pm - p0, region_cols), _col_sums(lm - lr0, region_cols)
                        for r in REGIONS:
                            # a per-pixel sum on the measuring grid, as a per-scale-pixel mean change x Hs Ws
                            k = (hs * ws) / (h * w) if up else 1.0
                            rows.append((frame_name, mode, s, bname, r, float(delta), ns[r], pc[r] * k, lc[r] * k,
                                         (sm - s0) * hs * ws if r == "all" else 0.0, hs * ws))
        n_frames += 1
        print(f"  {smp.name}: done ({time.time() - t0:.0f} s, {n_frames} frames)", file=sys.stderr, flush=True)
    if use_lr:
        say(f"re-traced left depth vs PNG: max |error| {trace_err:.4f} m over the {n_frames} frames; sky identical")

    args.out.mkdir(parents=True, exist_ok=True)
    with tsv_path.open("x", encoding="utf-8") as f:
        f.write("frame\tmode\tscale\tbin_px\tregion\tdelta_px\tn_offset_scale_px\tP_change_x_HsWs\t"
                "LR_change_x_HsWs\tS_change_x_HsWs\tHsWs\n")
        for r in rows:
            f.write("\t".join([r[0], r[1], str(r[2]), r[3], r[4], f"{r[5]:+.3f}", str(r[6]), f"{r[7]:.9e}",
                               f"{r[8]:.9e}", f"{r[9]:.9e}", str(r[10])]) + "\n")
    say(f"{n_frames} frames, {len(rows)} rows in {time.time() - t0:.0f} s; raw values: {tsv_path.name}")
    say("per offset pixel at the scale, pooled over frames; P = appearance, LR = left-right term (weighted), "
        "S = smoothness at the training weight / 2^s (region all only)")
    say("columns: mode, scale, bin, region, frames, offset px (scale) [full-res equivalent], argmin P grid/vertex, "
        "P'' near the minimum (per px^2 at 512), width (P < min + rise), argmin P+LR, argmin P+LR+S, LR'' , "
        f"per-frame argmin P median [min, max], bootstrap {args.bootstrap}x over frames: argmin P vertex 5-95%")
    say(f"{'mode':>9} {'s':>1} {'bin':>5} {'region':>8} {'fr':>3} {'px_s':>7} {'px_eq':>8} {'minP':>12} {'P_curv':>8} "
        f"{'width':>6} {'minP+LR':>12} {'minP+LR+S':>12} {'LR_curv':>8} {'per-frame minP':>22} {'boot 5-95%':>16}")
    rng = np.random.default_rng(0)
    summary = {}
    for mode, s in combos:
        for blo, bhi in bins:
            bname = _bin_name(blo, bhi)
            for region in REGIONS:
                sel = [r for r in rows if r[1] == mode and r[2] == s and r[3] == bname and r[4] == region]
                frames = sorted({r[0] for r in sel})
                per = []
                for fr in frames:
                    fr_rows = sorted((r for r in sel if r[0] == fr), key=lambda r: r[5])
                    if fr_rows[0][6] * 4 ** s < MIN_PIXELS:
                        continue
                    per.append((fr_rows[0][6], np.array([r[7] for r in fr_rows]), np.array([r[8] for r in fr_rows]),
                                np.array([r[9] for r in fr_rows])))
                if not per:
                    continue
                n = np.array([p[0] for p in per], dtype=float)
                Pf, Lf, Sf = (np.stack([p[i] for p in per]) for i in (1, 2, 3))
                P, LR, S = Pf.sum(0) / n.sum(), Lf.sum(0) / n.sum(), Sf.sum(0) / n.sum()
                out = []
                for curve in (P, P + LR, P + LR + S) if region == "all" else (P, P + LR):
                    i = int(np.argmin(curve))
                    out.append(f"{deltas[i]:+.2f}/{_parabola_vertex(deltas, curve, i):+.2f}")
                if len(out) == 2:
                    out.append("n/a")
                ip = int(np.argmin(P))
                curv = _curvature(deltas, P, float(deltas[ip]))
                lrc = _curvature(deltas, LR, 0.0)
                pf = np.array([deltas[int(np.argmin(p))] for p in Pf])
                boots = []
                for _ in range(args.bootstrap if len(per) > 1 else 0):
                    k = rng.integers(0, len(per), len(per))
                    c = Pf[k].sum(0) / n[k].sum()
                    boots.append(_parabola_vertex(deltas, c, int(np.argmin(c))))
                bt = f"[{np.percentile(boots, 5):+.2f}, {np.percentile(boots, 95):+.2f}]" if boots else "n/a"
                summary[(mode, s, bname, region)] = (deltas[ip], _parabola_vertex(deltas, P, ip))
                say(f"{mode:>9} {s:1d} {bname:>5} {region:>8} {len(per):3d} {int(n.sum()):7d} {int(n.sum()) * 4 ** s:8d} "
                    f"{out[0]:>12} {curv:8.4f} {_width(deltas, P, args.rise):6.2f} {out[1]:>12} {out[2]:>12} "
                    f"{lrc:8.4f} {np.median(pf):+6.2f} [{pf.min():+.2f}, {pf.max():+.2f}] {bt:>16}")
    # the loss sums the scales: the pooled sum over scales of each mode's change, per full-resolution pixel
    say()
    say("sum over the scales (as the loss adds them), region all, per full-resolution-equivalent pixel of scale 0's "
        "bin (P and P+LR, argmin vertex); scale 0 is shared by both modes")
    for mode in modes:
        for blo, bhi in bins:
            bname = _bin_name(blo, bhi)
            tot_p = np.zeros(len(deltas))
            tot_l = np.zeros(len(deltas))
            n0 = 0
            used = []
            base = {r[0] for r in rows if r[1] == "per-scale" and r[2] == 0 and r[3] == bname}
            for s in scales:
                m2 = mode if (mode, s) in combos else "per-scale"
                sel = [r for r in rows if r[1] == m2 and r[2] == s and r[3] == bname and r[4] == "all" and r[0] in base]
                if not sel:
                    continue
                used.append(s)
                for fr in sorted({r[0] for r in sel}):
                    fr_rows = sorted((r for r in sel if r[0] == fr), key=lambda r: r[5])
                    tot_p += np.array([r[7] for r in fr_rows]) / fr_rows[0][10]
                    tot_l += np.array([r[8] for r in fr_rows]) / fr_rows[0][10]
                    if s == 0:
                        n0 += fr_rows[0][6]
            if not n0:
                continue
            tot_p *= cfg.height * cfg.width / n0
            tot_l *= cfg.height * cfg.width / n0
            ip = int(np.argmin(tot_p))
            il = int(np.argmin(tot_p + tot_l))
            say(f"  {mode:>9} {bname:>5} scales {used}: argmin P {_parabola_vertex(deltas, tot_p, ip):+.2f}, "
                f"P'' {_curvature(deltas, tot_p, float(deltas[ip])):.4f}; argmin P+LR "
                f"{_parabola_vertex(deltas, tot_p + tot_l, il):+.2f}")
    with txt_path.open("x", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {txt_path} and {tsv_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
