"""Is fine texture the model's cue for "far"? The real frame blurred (Gaussian, sigma in pixels of the
1242-wide frame; the model sees it at 256 wide, 4.85x smaller) or sharpened (unsharp mask), through
each MODEL in fp32 onnxruntime: Abs Rel and median ratio above and below the horizon (the P2 row).

    REAL_ROOT=<KITTI 3D-object folder> python probes/blur_probe.py MODEL...
"""
import os
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from undemon.eval.depth_metrics import garg_crop_mask
from undemon.runtime.api import Model

sys.path.insert(0, str(Path(__file__).resolve().parents[3]))  # benchmarks/, for real_frame.load_frame
from real_frame import load_frame

root = Path(os.environ["REAL_ROOT"])
img, bgr, gt, cam = load_frame(root, "000008")
h, w = bgr.shape[:2]
mask = garg_crop_mask(h, w) & (gt > 1e-3) & (gt < 80)
rows = np.nonzero(mask)[0]
above = rows < cam.cy
f = bgr.astype(np.float32)
variants = {"original": f}
for s in (1.0, 2.0, 4.0, 8.0):
    variants[f"blur sigma {s:g}"] = cv2.GaussianBlur(f, (0, 0), s)
for a in (0.5, 1.0):
    variants[f"sharpen {a:g}"] = f + a * (f - cv2.GaussianBlur(f, (0, 0), 3.0))
tmp = Path(tempfile.mkdtemp())
for m in sys.argv[1:]:
    model = Model.load(Path(m), backend="onnxruntime", precision="fp32")
    print(m)
    for name, x in variants.items():
        path = tmp / "x.png"
        cv2.imwrite(str(path), np.clip(x + 0.5, 0, 255).astype(np.uint8))
        d = np.clip(np.nan_to_num(model.depth(str(path), cam).depth_m, nan=80), 1e-3, 80)
        g, p = gt[mask], d[mask]
        e = np.abs(p - g) / g
        print(f"  {name:15s} abs_rel {e.mean():.3f}  above {e[above].mean():.3f} (ratio {np.median(p[above] / g[above]):.2f})"
              f"  below {e[~above].mean():.3f} (ratio {np.median(p[~above] / g[~above]):.2f})")
