"""The paired checkpoints of both arms (pair.sh's folders) as one table: yaw offset b and t_err per
held-out drive, snippet ATE, held-out depth, real frame.   python pair_table.py PAIR_DIR [ARMS]
(ARMS: the arms' names, comma-separated, in the order to print them; default g,f)"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

pair = Path(sys.argv[1])
arms = sys.argv[2].split(",") if len(sys.argv) > 2 else ["g", "f"]
print("step  arm   b 00 / 01 / 02 (deg/frame)     mean b   t_err 00 / 01 / 02 %   mean   ATE snip m   "
      "held-out Abs Rel / d1   real frame Abs Rel")
steps = sorted({int(p.name.split("-")[1]) for p in pair.iterdir() if (p / "done").is_file()})
for step in steps:
    for arm in arms:
        d = pair / f"{arm}-{step}"
        if not (d / "done").is_file():
            continue
        yaw = json.loads((d / "yaw.json").read_text())
        depth = json.loads((d / "depth_heldout.json").read_text())
        real = json.loads((d / "real_kitti_000008.json").read_text())
        b = [r["b_deg"] for r in yaw]
        t = [r["t_err"] for r in yaw]
        real_abs = real["metrics"]["abs_rel"]
        print(f"{step:5d}  {arm}   {' / '.join(f'{v:+.4f}' for v in b)}   {np.mean(b):+.4f}   "
              f"{' / '.join(f'{v:4.1f}' for v in t)}   {np.mean(t):5.2f}   {np.mean([r['ate_snippet_m'] for r in yaw]):.4f}"
              f"       {depth['abs_rel']:.4f} / {depth['d1']:.3f}        {real_abs:.3f}")
