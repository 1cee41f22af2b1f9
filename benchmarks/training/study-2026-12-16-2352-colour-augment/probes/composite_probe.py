"""Real frame's top (above the horizon) over synthetic bottoms, and the other way: does the context decide?"""
import os, sys, numpy as np, cv2, tempfile, glob
from pathlib import Path
from undemon.eval.depth_metrics import garg_crop_mask
from undemon.runtime.api import Model
sys.path.insert(0, str(Path(__file__).resolve().parents[3]))  # benchmarks/, for real_frame.load_frame
from real_frame import load_frame
root = Path(os.environ['REAL_ROOT']); fid = '000008'  # the KITTI 3D-object folder (image_2, velodyne, calib)
img, bgr, gt, cam = load_frame(root, fid); h, w = bgr.shape[:2]
mask = garg_crop_mask(h, w) & (gt > 1e-3) & (gt < 80)
ys = np.arange(h)[:, None].repeat(w, 1); cy = int(cam.cy)
above = mask & (ys < cy); below = mask & (ys >= cy)
synths = sorted(glob.glob(os.environ['WORK'] + '/heldout/2000_01_01/*/image_02/data/00000000[2468]0.png'))[:8]
model = Model.load(Path(sys.argv[1]), backend='onnxruntime', precision='fp32')
def run(x):
    p_ = Path(tempfile.mkdtemp()) / 'x.png'; cv2.imwrite(str(p_), x)
    return np.clip(np.nan_to_num(model.depth(str(p_), cam).depth_m, nan=80), 1e-3, 80)
def score(d, m): return np.mean(np.abs(d[m] - gt[m]) / gt[m]), np.median(d[m] / gt[m])
d = run(bgr); print('real as is: above %.3f (ratio %.2f), below %.3f (ratio %.2f)' % (*score(d, above), *score(d, below)))
A, B = [], []
for s in synths:
    sy = cv2.resize(cv2.imread(s), (w, h), interpolation=cv2.INTER_LINEAR)
    top = bgr.copy(); top[cy:] = sy[cy:]      # real above the horizon, synthetic below
    bot = sy.copy(); bot[cy:] = bgr[cy:]      # synthetic above, real below
    A.append(score(run(top), above)); B.append(score(run(bot), below))
A, B = np.array(A), np.array(B)
print('real top + synthetic bottoms: above abs_rel %.3f-%.3f (median %.3f), ratio %.2f' % (A[:,0].min(), A[:,0].max(), np.median(A[:,0]), np.median(A[:,1])))
print('synthetic tops + real bottom: below abs_rel %.3f-%.3f (median %.3f), ratio %.2f' % (B[:,0].min(), B[:,0].max(), np.median(B[:,0]), np.median(B[:,1])))
# the real top flipped upside-down? no: the real top with its lower part greyed
grey = bgr.copy(); grey[cy:] = 110
print('real top + grey bottom: above %.3f (ratio %.2f)' % score(run(grey), above))
