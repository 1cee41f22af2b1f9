"""Render the close streets of a ``*-close`` preset and link the rest from a folder of its base preset.

    python render_close.py BASE_DIR OUT_DIR --preset train-close --seed S --sequences N --frames F
           [--layout raw] [--only-close]

BASE_DIR holds drives 0..N-1 of the base preset (train for train-close, heldout for heldout-close)
with the same seed, frames, size and layout, as ``undemon-synth`` wrote them. A drive whose street
is not close is the same drive in both presets, pixel for pixel (the generator's tests check it;
this script checks frame 1 of the first such drive again against BASE_DIR's bytes), so it is
linked; a close drive is rendered into OUT_DIR, on 2 processes. ``--only-close``: write only the
close drives (with their own indices), no links and no splits: a held-out set of close streets.
"""
import argparse
import json
import os
import shutil
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path


from undemon.data.synth.presets import get_preset
from undemon.data.synth.sequence import make_sequence
from undemon.data.synth.writer import DATE, _frame_job, _png, _Writer, drive_folder

p = argparse.ArgumentParser()
p.add_argument("base", type=Path)
p.add_argument("out", type=Path)
p.add_argument("--preset", required=True)
p.add_argument("--seed", type=int, required=True)
p.add_argument("--sequences", type=int, required=True)
p.add_argument("--frames", type=int, required=True)
p.add_argument("--height", type=int, default=128)
p.add_argument("--width", type=int, default=256)
p.add_argument("--layout", default="raw")
p.add_argument("--only-close", action="store_true")
a = p.parse_args()
cfg = get_preset(a.preset)
assert cfg.close_frontage_probability > 0, "not a close preset"
info = json.loads((a.base / "synth.json").read_text())
for key in ("seed", "frames", "height", "width", "layout"):
    assert info[key] == getattr(a, key), f"{a.base}: {key} {info[key]} != {getattr(a, key)}"
assert a.only_close or info["sequences"] >= a.sequences
a.out.mkdir(parents=True, exist_ok=False)
writer = _Writer(a.out, a.layout)
raw, odo = a.layout in ("raw", "both"), a.layout in ("odometry", "both")
close, checked = [], False
with ProcessPoolExecutor(max_workers=2) as pool:
    for k in range(a.sequences):
        seq = make_sequence(a.seed, k, a.frames, a.height, a.width, preset=a.preset)
        if seq.scene.road.close_frontage:
            close.append(k)
            writer.calibration(seq)
            jobs = [pool.submit(_frame_job, a.out, a.layout, a.seed, k, a.frames, a.height, a.width, i, a.preset)
                    for i in range(a.frames)]
            writer.files += sum(j.result() for j in jobs)
            writer.trajectory(seq)
            print(f"drive {k}: close, rendered", flush=True)
            continue
        if a.only_close:
            continue
        if not checked:  # the same drive as the base preset's, to the byte
            left = _png(seq.render(1).left)
            base_png = (a.base / drive_folder(k) / "image_02" / "data" / f"{1:010d}.png").read_bytes() if raw else \
                (a.base / "sequences" / f"{k:02d}" / "image_2" / f"{1:06d}.png").read_bytes()
            if left != base_png:
                sys.exit(f"drive {k} is not close but its frame 1 differs from {a.base}'s")
            checked = True
        if raw:
            (a.out / DATE).mkdir(parents=True, exist_ok=True)
            os.symlink((a.base / drive_folder(k)).resolve(), a.out / drive_folder(k))
        if odo:
            for sub in ("sequences", "poses"):
                (a.out / sub).mkdir(parents=True, exist_ok=True)
            os.symlink((a.base / "sequences" / f"{k:02d}").resolve(), a.out / "sequences" / f"{k:02d}")
            os.symlink((a.base / "poses" / f"{k:02d}.txt").resolve(), a.out / "poses" / f"{k:02d}.txt")
        print(f"drive {k}: not close, linked", flush=True)
if raw:
    for name in ("calib_cam_to_cam.txt", "calib_velo_to_cam.txt"):
        target = a.out / DATE / name
        if not target.exists():
            shutil.copy(a.base / DATE / name, target)
if not a.only_close:
    shutil.copytree(a.base / "splits", a.out / "splits")
info.update(preset=a.preset, sequences=a.sequences, close_drives=close,
            linked_from=None if a.only_close else str(a.base.resolve()),
            drives=[drive_folder(k) for k in (close if a.only_close else range(a.sequences))])
(a.out / "synth.json").write_text(json.dumps(info, indent=2) + "\n")
print(f"{len(close)} close drives of {a.sequences} rendered: {close}")
