"""centring_check.sh's JSON files as one table: per variant and drive set, the mean t_err (drives
that have it), snippet ATE, RPE r, step r and path length, and the drives whose t_err fell.
    python centring_table.py JSON_DIR"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

root = Path(sys.argv[1])
VARIANTS = {"plain": "one way (default)", "centre": "--centre-principal-point",
            "both": "--mirror-average --both-directions", "centre_both": "all three",
            "dirs": "--both-directions", "centre_dirs": "--centre-principal-point --both-directions"}
runs: dict[tuple[str, str], dict[str, dict]] = {}
for path in sorted(root.glob("*.json")):
    variant, drive_set, drive = path.stem.rsplit("-", 2)
    runs.setdefault((variant, drive_set), {})[drive] = json.loads(path.read_text())
print(f"{root}")
print("variant                              set        drives  t_err %  ATE snip m  RPE r deg  step r  length x"
      "  t_err lower than one way")
for drive_set in ("heldout", "s1"):
    plain = runs.get(("plain", drive_set), {})
    for variant, label in VARIANTS.items():
        got = runs.get((variant, drive_set))
        if not got:
            continue
        t = [m["t_err_pct"] for m in got.values() if m["t_err_pct"] is not None]
        means = [np.mean([m[key] for m in got.values()]) for key in ("ate_snippet_m", "rpe_rot_rmse_deg",
                                                                      "step_corr", "length_ratio")]
        row = (f"{label:36} {drive_set:8} {len(got):6d}  {np.mean(t):7.2f}  {means[0]:10.4f}  {means[1]:9.4f}"
               f"  {means[2]:6.3f}  {means[3]:8.3f}")
        if variant != "plain":
            lower = sum(1 for d, m in got.items() if m["t_err_pct"] is not None and d in plain
                        and m["t_err_pct"] < plain[d]["t_err_pct"])
            row += f"  {lower} of {len(t)}"
        print(row)
