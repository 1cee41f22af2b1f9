"""Depth of the exact synthetic depth in the band just above the horizon (the rows the real frame's LiDAR covers there),
by thirds of the width, over the training drives: the prior a model falls back on there.

    python probes/band_depth_synth.py   (reads /work/data5/synth: drives 0000-0019 of undemon-synth --seed 0, 128x256)
"""
import numpy as np, glob
from undemon.formats.depth_png import read_depth_png
# rows 150-173 of 375 -> 51.2-59.0 of 128 (y scale 128/375); columns thirds
r0, r1 = int(150 * 128 / 375), int(round(173 * 128 / 375))
vals = {k: [] for k in ('left', 'centre', 'right')}; sky = {k: [0, 0] for k in vals}
files = sorted(glob.glob('/work/data5/synth/2000_01_01/*drive_00[01]?_sync/proj_depth/groundtruth/image_02/*.png'))[::5]
for f in files:
    d = read_depth_png(f)[r0:r1]
    for k, (c0, c1) in zip(vals, ((0, 85), (85, 171), (171, 256))):
        b = d[:, c0:c1]; vals[k].append(b[b > 0]); sky[k][0] += (b == 0).sum(); sky[k][1] += b.size
print(f'{len(files)} synthetic frames (drives 0000-0019, every 5th), rows {r0}-{r1} of 128 (the real frame rows 150-173)')
for k in vals:
    v = np.concatenate(vals[k]); q = np.percentile(v, [25, 50, 75])
    print(f'  {k:6s} depth quartiles {q[0]:5.1f} {q[1]:5.1f} {q[2]:5.1f} m, share > 40 m {np.mean(v > 40):.2f}, sky share {sky[k][0] / sky[k][1]:.2f}')
