"""How the real frame's error moves when its appearance changes (blur, contrast, colour): which cue the model reads."""
import os, sys, numpy as np, cv2, tempfile
from pathlib import Path
from undemon.eval.depth_metrics import garg_crop_mask
from undemon.runtime.api import Model
sys.path.insert(0, str(Path(__file__).resolve().parents[3]))  # benchmarks/, for real_frame.load_frame
from real_frame import load_frame
root = Path(os.environ['REAL_ROOT']); fid = '000008'  # the KITTI 3D-object folder (image_2, velodyne, calib)
img, bgr, gt, cam = load_frame(root, fid); h, w = bgr.shape[:2]
mask = garg_crop_mask(h, w) & (gt > 1e-3) & (gt < 80)
ys, _ = np.nonzero(mask); up = ys < 190
f = bgr.astype(np.float32) / 255
def gray_world(x): return np.clip(x * (x.mean() / x.reshape(-1, 3).mean(0)), 0, 1)
variants = {'original': f}
for c in (0.5, 0.7, 0.8, 0.9, 1.2):
    variants[f'contrast{c}'] = np.clip(f.mean() + c * (f - f.mean()), 0, 1)
for g in (0.7, 1.3):
    variants[f'std-gamma{g}'] = f ** g
variants['shadow-lift'] = np.clip(f + 0.12 * (1 - f) ** 3, 0, 1)
for m in sys.argv[1:]:
    model = Model.load(Path(m), backend='onnxruntime', precision='fp32')
    print(m)
    for name, x in variants.items():
        p_ = Path(tempfile.mkdtemp()) / 'x.png'; cv2.imwrite(str(p_), (x * 255 + 0.5).astype(np.uint8))
        d = np.clip(np.nan_to_num(model.depth(str(p_), cam).depth_m, nan=80), 1e-3, 80)
        g, p = gt[mask], d[mask]; e = np.abs(p - g) / g
        print(f'  {name:12s} abs_rel {e.mean():.3f} upper {e[up].mean():.3f} (ratio {np.median(p[up]/g[up]):.2f}) lower {e[~up].mean():.3f} (ratio {np.median(p[~up]/g[~up]):.2f})')
    # error of the original by luminance in the upper region
    d = np.clip(np.nan_to_num(model.depth(str(img), cam).depth_m, nan=80), 1e-3, 80)
    lum = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)[mask].astype(np.float32) / 255
    g, p = gt[mask], d[mask]; e = np.abs(p - g) / g
    for a, b in [(0, .15), (.15, .3), (.3, .5), (.5, .7), (.7, 1.01)]:
        s = up & (lum >= a) & (lum < b)
        if s.sum(): print(f'  upper lum {a:.2f}-{b:.2f}: n {s.sum():5d} gt median {np.median(g[s]):5.1f} m ratio {np.median(p[s]/g[s]):.2f} abs_rel {e[s].mean():.3f}')
