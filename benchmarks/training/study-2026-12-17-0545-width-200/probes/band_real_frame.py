"""The real frame's LiDAR pixels above the horizon (rows 150-173 of 375: the scanner sees nothing higher) by thirds of
the width: LiDAR median, the model's median (fp32 onnxruntime) and their ratio.

    REAL_ROOT=<KITTI 3D-object folder> python probes/band_real_frame.py MODEL...
"""
import os, sys, numpy as np
from pathlib import Path
sys.path.insert(0, 'benchmarks')
from real_frame import load_frame
from undemon.eval.depth_metrics import garg_crop_mask
from undemon.runtime.api import Model
img, bgr, gt, cam = load_frame(Path(os.environ['REAL_ROOT']), '000008')
h, w = bgr.shape[:2]
mask = garg_crop_mask(h, w) & (gt > 1e-3) & (gt < 80)
for m in sys.argv[1:]:
    d = np.clip(np.nan_to_num(Model.load(Path(m), backend='onnxruntime', precision='fp32').depth(str(img), cam).depth_m, nan=80), 1e-3, 80)
    print(m)
    for name, c0, c1 in (('left', 0, 414), ('centre', 414, 828), ('right', 828, 1242)):
        for rn, r0, r1 in (('rows 150-173', 150, 173), ('rows <150', 0, 150)):
            s = mask.copy(); s[:, :c0] = False; s[:, c1:] = False; s[:r0] = False; s[r1:] = False
            if s.sum() < 20: continue
            g, p = gt[s], d[s]
            print(f'  {name:6s} {rn:12s} n {s.sum():5d} lidar median {np.median(g):5.1f} m  pred median {np.median(p):5.1f} m  ratio {np.median(p/g):.2f}')
