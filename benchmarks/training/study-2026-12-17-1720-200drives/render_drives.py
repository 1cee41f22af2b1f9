"""Render drives FIRST..LAST-1 of one generator seed and preset into an existing raw-layout folder.

undemon-synth renders drives 0..N-1 in one go; this renders a range of them, as it would (the same
make_sequence and writer, so drive k is byte for byte the drive k that undemon-synth writes), to finish a
render that was stopped part way or to split one over processes. Splits and synth.json are not written.
    python render_drives.py OUT SEED PRESET FIRST LAST [--frames 100 --height 128 --width 256]
"""
from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

from undemon.data.synth.sequence import make_sequence
from undemon.data.synth.writer import _Writer, drive_folder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("seed", type=int)
    parser.add_argument("preset")
    parser.add_argument("first", type=int)
    parser.add_argument("last", type=int)
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--height", type=int, default=128)
    parser.add_argument("--width", type=int, default=256)
    args = parser.parse_args()
    writer = _Writer(args.out, "raw")
    for k in range(args.first, args.last):
        start = time.perf_counter()
        folder = args.out / drive_folder(k)
        if folder.exists():
            shutil.rmtree(folder)  # a drive left part-written by a stopped render
        seq = make_sequence(args.seed, k, args.frames, args.height, args.width, preset=args.preset)
        writer.calibration(seq)
        for i in range(args.frames):
            writer.frame(seq, i)
        writer.trajectory(seq)
        print(f"drive {k}: {time.perf_counter() - start:.1f} s", flush=True)
    sys.exit(0)


if __name__ == "__main__":
    main()
