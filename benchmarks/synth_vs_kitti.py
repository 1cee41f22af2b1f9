"""Figure: a real KITTI frame | a frame of the current synthetic generator | (optionally) an older one.

Usage: python benchmarks/synth_vs_kitti.py KITTI_PNG OUT.png [--old-frame PNG] [--seed 0] [--index 1]
       [--frame 20] [--preset train] [--compare-preset PRESET] [--scale 0.667]

KITTI_PNG is a left colour image of KITTI (1242x375, e.g. ``image_2/000008.png`` of the 3D object
benchmark). The synthetic frame is rendered here at 1242x375 (``make_sequence(seed, index, ...)``,
left image of frame ``--frame``). ``--old-frame`` is a 1242x375 left image written by an older
generator (``undemon-synth OUT --sequences 1 --frames 3 --height 375 --width 1242`` run from a
``git archive`` of an older commit). ``--compare-preset`` adds the same frame of the same drive
under another preset (``train`` beside ``train-close``: the same street built two ways). The panels are stacked top to bottom with a title strip each,
and the figure is scaled by ``--scale``.
"""

from __future__ import annotations

import argparse

import cv2
import numpy as np

from undemon.atomic import atomic_path
from undemon.data.synth import make_sequence


def _titled(img_bgr: np.ndarray, title: str, width: int) -> np.ndarray:
    img = cv2.resize(img_bgr, (width, round(img_bgr.shape[0] * width / img_bgr.shape[1])), interpolation=cv2.INTER_AREA)
    strip = np.full((28, width, 3), 255, np.uint8)
    cv2.putText(strip, title, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    return np.vstack([strip, img])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kitti")
    ap.add_argument("out")
    ap.add_argument("--old-frame", default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--index", type=int, default=1)
    ap.add_argument("--frame", type=int, default=20)
    ap.add_argument("--preset", default="train")
    ap.add_argument("--compare-preset", default=None)
    ap.add_argument("--scale", type=float, default=0.667)
    args = ap.parse_args()
    kitti = cv2.imread(args.kitti, cv2.IMREAD_COLOR)
    if kitti is None:
        raise SystemExit(f"error: {args.kitti}: not a readable image")
    seq = make_sequence(args.seed, args.index, args.frame + 1, 375, 1242, preset=args.preset)
    synth = seq.render(args.frame).left[..., ::-1]
    width = round(1242 * args.scale)
    panels = [_titled(kitti, "real KITTI frame", width),
              _titled(synth, f"undemon-synth now (preset {args.preset}, seed {args.seed}, drive {args.index}, "
                             f"frame {args.frame})", width)]
    if args.compare_preset:
        other = make_sequence(args.seed, args.index, args.frame + 1, 375, 1242, preset=args.compare_preset)
        panels.append(_titled(other.render(args.frame).left[..., ::-1],
                              f"the same drive and frame under preset {args.compare_preset}", width))
    if args.old_frame:
        old = cv2.imread(args.old_frame, cv2.IMREAD_COLOR)
        if old is None:
            raise SystemExit(f"error: {args.old_frame}: not a readable image")
        panels.append(_titled(old, "undemon-synth before (seed 0, drive 0, frame 1)", width))
    with atomic_path(args.out) as tmp:
        ok, buf = cv2.imencode(".png", np.vstack(panels))
        if not ok:
            raise SystemExit(f"error: {args.out}: cannot encode")
        with open(tmp, "wb") as f:
            f.write(buf.tobytes())


if __name__ == "__main__":
    main()
