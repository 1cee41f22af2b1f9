"""Depth of the band above the horizon (rows 51-59 of 128: the real frame's LiDAR rows above the
horizon) by thirds of the width, from rendered left views of seed 0's drives of each preset named
(no files written): python band_by_preset.py DRIVES PRESET [PRESET ...]"""
import sys

import numpy as np

from undemon.data.synth import make_sequence
from undemon.data.synth.render import render_view

r0, r1 = 51, 59
drives, presets = int(sys.argv[1]), sys.argv[2:]
frames, every = 60, 10
for preset in presets:
    vals = {k: [] for k in ('left', 'centre', 'right')}
    close = 0
    for d in range(drives):
        seq = make_sequence(0, d, frames, 128, 256, preset=preset, photos=False)
        close += seq.scene.road.close_frontage
        for i in range(0, frames, every):
            depth = render_view(seq.scene, seq.trajectory.poses[i], seq.camera)[1].depth[r0:r1]
            for k, (c0, c1) in zip(vals, ((0, 85), (85, 171), (171, 256))):
                b = depth[:, c0:c1]
                vals[k].append(b[np.isfinite(b) & (b > 0)])
    print(f'{drives} drives x {frames // every} frames of seed 0, preset {preset} ({close} close streets), '
          f'rows {r0}-{r1} of 128')
    for k in vals:
        v = np.concatenate(vals[k])
        q = np.percentile(v, [25, 50, 75])
        print(f'  {k:6s} depth quartiles {q[0]:5.1f} {q[1]:5.1f} {q[2]:5.1f} m')
