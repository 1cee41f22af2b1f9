"""Frames/s of the synthetic generator (``generate``, what ``undemon-synth`` runs), one process.

Usage: python benchmarks/synth/bench_synth.py [--before DIR] [--preset NAME] [--sequences 2] [--frames 30]
``--before DIR``: load ``undemon.data.synth`` from an older source tree DIR (``git archive`` of a commit)
to time the old generator with the same harness. Pause the lead's training while timing (see the
helper guide); this script does that itself when /tmp/undemon-train.pid exists, and resumes it at exit.
"""

from __future__ import annotations

import argparse
import atexit
import os
import signal
import subprocess
import sys
import tempfile
import time

PID_FILE = "/tmp/undemon-train.pid"


def _signal_training(sig: int) -> None:
    try:
        os.kill(int(open(PID_FILE).read().strip()), sig)
    except (OSError, ValueError):
        pass


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", default=None)
    ap.add_argument("--preset", default=None)
    ap.add_argument("--sequences", type=int, default=2)
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--height", type=int, default=128)
    ap.add_argument("--width", type=int, default=256)
    args = ap.parse_args()
    import undemon.data
    if args.before:
        undemon.data.__path__.insert(0, os.path.join(args.before, "undemon", "data"))
    from undemon.data.synth import generate
    import undemon.data.synth as synth
    _signal_training(signal.SIGSTOP)
    atexit.register(_signal_training, signal.SIGCONT)
    print(time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()), "synth from", os.path.dirname(synth.__file__))
    print(subprocess.run("lscpu | grep 'Model name'; nproc; uptime", shell=True, capture_output=True,
                         text=True).stdout.strip())
    kw = {} if args.preset is None else {"preset": args.preset}
    cpu0 = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        s = generate(os.path.join(tmp, "out"), layout="both", sequences=args.sequences, frames=args.frames,
                     height=args.height, width=args.width, seed=0, **kw)
    print(f"preset={args.preset or 'default'} {s.sequences}x{s.frames} frames at {s.width}x{s.height}: "
          f"{s.seconds:.1f} s, {s.frames_per_second:.2f} frames/s wall, "
          f"{s.sequences * s.frames / (time.process_time() - cpu0):.2f} frames per CPU second "
          f"(stereo frame + depth + velodyne, both layouts)")
    print(subprocess.run("uptime", shell=True, capture_output=True, text=True).stdout.strip())
    sys.stdout.flush()


if __name__ == "__main__":
    main()
