"""The road layouts of the training drives by seed (drive_layout: no rendering): share of residential streets,
of close frontage, mean lanes a direction and curb-to-curb width (m), for the drives each run trained on."""
import numpy as np

from undemon.data.synth.sequence import drive_layout

for seed, drives in ((0, range(26)), (2, range(76)), (3, range(100))):
    layouts = [drive_layout(seed, k, 100, "train-close") for k in drives]
    residential = np.mean([x.residential for x in layouts])
    close = np.mean([x.close_frontage for x in layouts])
    lanes = np.mean([x.lanes for x in layouts])
    width = np.mean([x.curb_right - x.curb_left for x in layouts])
    print(f"seed {seed}, drives {drives.start}-{drives.stop - 1}: residential {residential:.2f}, "
          f"close frontage {close:.2f}, lanes {lanes:.2f}, curb to curb {width:.2f} m")
