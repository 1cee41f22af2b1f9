"""OpenVINO's CPU pinning with several processes side by side: the bundled int8 DispNet in N processes
at once, each compiled as the runtime compiles it (latency hint, one stream, T threads) with
ENABLE_CPU_PINNING on or off, each timing 150 inferences of one 128x256 input after 10 untimed.

    python pinning.py --processes 2 --threads 1 --rounds 2      (prints one line per process and round)

Rounds alternate on, off, off, on, ... (A-B-B-A); every process of a round runs at the same time.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

MODEL = Path(__file__).resolve().parents[2] / "models" / "default" / "disp_int8.onnx"
CHILD = """
import sys, time, numpy as np, openvino as ov
from openvino.frontend import FrontEndManager
fe = FrontEndManager().load_by_framework("onnx")
model = fe.convert(fe.load(sys.argv[1]))
config = {"PERFORMANCE_HINT": "LATENCY", "NUM_STREAMS": "1", "INFERENCE_NUM_THREADS": sys.argv[2],
          "ENABLE_CPU_PINNING": sys.argv[3] == "on"}
request = ov.Core().compile_model(model, "CPU", config).create_infer_request()
x = np.random.default_rng(0).random((1, 3, 128, 256), dtype=np.float32)
for _ in range(10):
    request.infer({0: x})
t = time.perf_counter()
for _ in range(150):
    request.infer({0: x})
print(f"{(time.perf_counter() - t) / 150 * 1000:.2f}")
"""


def round_of(processes: int, threads: int, pinning: str) -> list[str]:
    """Each process's mean ms per inference, all started together."""
    children = [subprocess.Popen([sys.executable, "-c", CHILD, str(MODEL), str(threads), pinning],
                                 stdout=subprocess.PIPE, text=True) for _ in range(processes)]
    return [c.communicate()[0].strip() for c in children]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=2, help="A-B-B-A blocks (on, off, off, on)")
    args = ap.parse_args()
    print(f"# {time.strftime('%Y-%m-%dT%H:%MZ', time.gmtime())}: {args.processes} processes at once, "
          f"{args.threads} thread(s) each, {MODEL.name}; ms per inference of each process", flush=True)
    for block in range(args.rounds):
        for pinning in ("on", "off", "off", "on"):
            print(f"block {block + 1} pinning {pinning:3}: " + " ".join(round_of(args.processes, args.threads, pinning)),
                  flush=True)


if __name__ == "__main__":
    main()
