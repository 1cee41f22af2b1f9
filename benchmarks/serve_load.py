"""Load test of ``undemon-serve`` on loopback, against ``undemon-infer depth`` on a folder of the
same images, measured in the same run (the training job paused meanwhile).

    python benchmarks/serve_load.py [--clients 8] [--requests 200] [--rounds 4] [--cli-images 100]

One server (default queue) stays up for the whole run; ``--rounds`` times, interleaved (the
machine is shared and its speed drifts: each round compares the two side by side):
``undemon-infer depth FOLDER --save npy`` on ``--cli-images`` copies of samples/street.png
(1242x375), then ``--clients`` clients each sending ``--requests / --rounds`` POST /depth of that
PNG (answer: the float32 .npy, what ``--save npy`` writes) on keep-alive connections. Then a
server with ``--queue-size 1`` gets a quarter of the requests, to show the 503 + Retry-After path
(clients count a 503 and go on, no retry). Reports p50 / p99 latency, errors by status,
throughput against the CLI's (per round and overall), and the server's RSS sampled every 0.25 s
over all rounds. Raw output: benchmarks/serve/YYYY-MM-DD_HHMMSS_load.{json,txt}. Every run is bounded:
a request times out after 60 s, the whole script after 330 s (the training pause stays < 6 min).
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "samples" / "street.png"
OUT_DIR = ROOT / "benchmarks" / "serve"
TRAIN_PID = Path("/work/notes/train.pid")
HARD_LIMIT_S = 330


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def cpu_name() -> str:
    out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    match = re.search(r"Model name:\s*(.+)", out)
    return match.group(1).strip() if match else "unknown"


class Paused:
    """SIGSTOP the training job's process group for the block, SIGCONT always afterwards."""

    def __init__(self) -> None:
        self.pgid: int | None = None

    def __enter__(self) -> "Paused":
        if TRAIN_PID.is_file():
            try:
                pgid = int(TRAIN_PID.read_text().split()[0])
                os.killpg(pgid, signal.SIGSTOP)
                self.pgid = pgid
                print(f"paused process group {pgid} at {time.strftime('%H:%M:%S')}", file=sys.stderr)
            except (ValueError, ProcessLookupError, PermissionError):
                self.pgid = None
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGALRM):
            signal.signal(sig, self._abort)
        signal.alarm(HARD_LIMIT_S)
        return self

    def _abort(self, signum: int, _frame: object) -> None:
        self.resume()
        raise SystemExit(f"stopped by signal {signum}")

    def resume(self) -> None:
        if self.pgid is not None:
            os.killpg(self.pgid, signal.SIGCONT)
            print(f"resumed process group {self.pgid} at {time.strftime('%H:%M:%S')}", file=sys.stderr)
            self.pgid = None

    def __exit__(self, *exc: object) -> None:
        signal.alarm(0)
        self.resume()


def run_cli(folder: Path, out: Path) -> dict:
    cmd = ["undemon-infer", "depth", str(folder), "--save", "npy", "--out", str(out)]
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"undemon-infer failed: {proc.stderr}")
    n = len(list(folder.glob("*.png")))
    match = re.search(r"mean ([\d.]+) ms per image", proc.stdout)
    mean_ms = float(match.group(1)) if match else float("nan")
    return {"command": " ".join(cmd[:2] + ["FOLDER"] + cmd[3:5] + ["--out", "OUT"]), "images": n,
            "wall_s": wall, "images_per_s_wall": n / wall, "mean_ms_per_image": mean_ms,
            "images_per_s": 1000.0 / mean_ms, "stdout": proc.stdout.strip(), "stderr": proc.stderr.strip()}


def start_server(*args: str) -> tuple[subprocess.Popen, int, list[str]]:
    cmd = ["undemon-serve", "--port", "0", *args]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines = []
    assert proc.stderr is not None
    while True:
        line = proc.stderr.readline()
        if not line:
            raise SystemExit(f"undemon-serve did not start: {''.join(lines)}")
        lines.append(line.rstrip())
        match = re.search(r"serving on http://127\.0\.0\.1:(\d+) ", line)
        if match:
            threading.Thread(target=lambda: [lines.append(x.rstrip()) for x in proc.stderr], daemon=True).start()
            return proc, int(match.group(1)), lines


def load(port: int, pid: int, clients: int, requests: int, body: bytes) -> dict:
    latencies: list[float] = []
    statuses: dict[str, int] = {}
    retry_after: set[str] = set()
    lock = threading.Lock()
    rss: list[tuple[float, float]] = []
    done = threading.Event()

    def sample_rss() -> None:
        t0 = time.perf_counter()
        while not done.is_set():
            rss.append((time.perf_counter() - t0, rss_mb(pid)))
            done.wait(0.25)

    def client() -> None:
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
        for _ in range(requests):
            start = time.perf_counter()
            try:
                conn.request("POST", "/depth?format=npy", body, {"Content-Type": "image/png"})
                resp = conn.getresponse()
                data = resp.read()
                status = str(resp.status)
                if resp.status == 200 and len(data) != 375 * 1242 * 4 + 128:
                    status = "200-short"
                if resp.status == 503:
                    with lock:
                        retry_after.add(resp.getheader("Retry-After") or "missing")
                if resp.getheader("Connection", "").lower() == "close":
                    conn.close()
                    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
            except (OSError, http.client.HTTPException) as exc:
                status = type(exc).__name__
                conn.close()
                conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
            elapsed = time.perf_counter() - start
            with lock:
                statuses[status] = statuses.get(status, 0) + 1
                if status == "200":
                    latencies.append(elapsed)
        conn.close()

    sampler = threading.Thread(target=sample_rss, daemon=True)
    sampler.start()
    threads = [threading.Thread(target=client) for _ in range(clients)]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - start
    done.set()
    sampler.join()
    rss.append((wall, rss_mb(pid)))
    lat = np.array(latencies) * 1000
    ok = statuses.get("200", 0)
    rss_values = np.array([r for _, r in rss])
    third = max(1, len(rss_values) // 3)
    return {"clients": clients, "requests_per_client": requests, "requests": clients * requests, "wall_s": wall,
            "statuses": statuses, "ok": ok, "ok_per_s": ok / wall,
            "p50_ms": float(np.percentile(lat, 50)) if ok else None,
            "p90_ms": float(np.percentile(lat, 90)) if ok else None,
            "p99_ms": float(np.percentile(lat, 99)) if ok else None,
            "max_ms": float(lat.max()) if ok else None, "retry_after_values": sorted(retry_after),
            "rss_mb": {"first": float(rss_values[0]), "max": float(rss_values.max()), "last": float(rss_values[-1]),
                       "mean_first_third": float(rss_values[:third].mean()),
                       "mean_last_third": float(rss_values[-third:].mean()), "samples": len(rss_values)},
            "rss_trace": rss, "latencies_s": latencies}


def metrics(port: int) -> str:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    conn.request("GET", "/metrics")
    text = conn.getresponse().read().decode()
    conn.close()
    return "\n".join(ln for ln in text.splitlines() if ln.startswith(("undemon_requests_total", "undemon_rejected",
                                                                       "undemon_errors")))


def start_and_warm(server_args: list[str], clients: int, body: bytes) -> tuple[subprocess.Popen, int, list[str]]:
    proc, port, lines = start_server(*server_args)
    load(port, proc.pid, clients, 2, body)  # warm-up: first runs, connections
    return proc, port, lines


def stop(proc: subprocess.Popen) -> int:
    proc.send_signal(signal.SIGTERM)
    return proc.wait(60)


def merge(parts: list[dict], lat_all: list[float], rss_all: list[tuple[float, float]]) -> dict:
    """One result over several ``load`` runs on the same server."""
    statuses: dict[str, int] = {}
    for r in parts:
        for k, v in r["statuses"].items():
            statuses[k] = statuses.get(k, 0) + v
    wall = sum(r["wall_s"] for r in parts)
    ok = statuses.get("200", 0)
    lat = np.array(lat_all) * 1000
    rss_values = np.array([r for _, r in rss_all])
    third = max(1, len(rss_values) // 3)
    return {"clients": parts[0]["clients"], "requests_per_client": sum(r["requests_per_client"] for r in parts),
            "requests": sum(r["requests"] for r in parts), "wall_s": wall, "statuses": statuses, "ok": ok,
            "ok_per_s": ok / wall, "p50_ms": float(np.percentile(lat, 50)), "p90_ms": float(np.percentile(lat, 90)),
            "p99_ms": float(np.percentile(lat, 99)), "max_ms": float(lat.max()),
            "retry_after_values": sorted({v for r in parts for v in r["retry_after_values"]}),
            "rss_mb": {"first": float(rss_values[0]), "max": float(rss_values.max()), "last": float(rss_values[-1]),
                       "mean_first_third": float(rss_values[:third].mean()),
                       "mean_last_third": float(rss_values[-third:].mean()), "samples": len(rss_values)}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--requests", type=int, default=200, help="per client, over all rounds")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--cli-images", type=int, default=100, help="per round")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%d_%H%M%S")
    body = SAMPLE.read_bytes()
    workers = ["--workers", str(args.workers)] if args.workers else []
    per_round = max(1, args.requests // args.rounds)
    report: dict = {"date_utc": stamp, "cpu": cpu_name(), "cores": os.cpu_count(), "sample": "samples/street.png",
                    "command": "python benchmarks/serve_load.py " + " ".join(sys.argv[1:]), "rounds": []}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "images"
        folder.mkdir()
        for i in range(args.cli_images):
            shutil.copyfile(SAMPLE, folder / f"{i:06d}.png")
        with Paused() as pause:
            report["training_paused"] = pause.pgid is not None
            proc, port, lines = start_and_warm(workers, args.clients, body)
            t0 = time.perf_counter()
            parts, lat_all, rss_all = [], [], []
            try:
                for k in range(args.rounds):
                    cli = run_cli(folder, Path(tmp) / f"out{k}")
                    part = load(port, proc.pid, args.clients, per_round, body)
                    offset = time.perf_counter() - t0 - part["wall_s"]
                    rss_all += [(offset + t, r) for t, r in part.pop("rss_trace")]
                    lat_all += part.pop("latencies_s")
                    parts.append(part)
                    report["rounds"].append({"cli": cli, "serve": part,
                                             "ratio": part["ok_per_s"] / cli["images_per_s"]})
                served = merge(parts, lat_all, rss_all)
                served["metrics"] = metrics(port)
            finally:
                code = stop(proc)
            served |= {"label": "default queue", "server_command": "undemon-serve --port 0 " + " ".join(workers),
                       "server_exit": code, "server_stderr": lines,
                       "rss_trace": [(round(t, 2), round(r, 1)) for t, r in rss_all]}
            report["serve"] = served
            small_args = [*workers, "--queue-size", "1"]
            proc, port, lines = start_and_warm(small_args, args.clients, body)
            try:
                small = load(port, proc.pid, args.clients, max(1, args.requests // 4), body)
                small.pop("latencies_s")
                small["metrics"] = metrics(port)
            finally:
                code = stop(proc)
            small |= {"label": "queue too small", "server_command": "undemon-serve --port 0 " + " ".join(small_args),
                      "server_exit": code, "server_stderr": lines}
            report["serve_small_queue"] = small
    cli_images = sum(r["cli"]["images"] for r in report["rounds"])
    cli_seconds = sum(r["cli"]["images"] * r["cli"]["mean_ms_per_image"] / 1000 for r in report["rounds"])
    report["cli_images_per_s"] = cli_images / cli_seconds
    report["throughput_vs_cli"] = report["serve"]["ok_per_s"] / report["cli_images_per_s"]
    report["p99_over_p50"] = report["serve"]["p99_ms"] / report["serve"]["p50_ms"]
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    (OUT_DIR / f"{stamp}_load.json").write_text(json.dumps(report, indent=1) + "\n")
    out = [f"undemon-serve load test {stamp} UTC on {report['cpu']} ({report['cores']} cores); training paused: "
           f"{report['training_paused']}", f"command: {report['command']}"]
    for k, r in enumerate(report["rounds"]):
        out.append(f"round {k}: CLI {r['cli']['stdout']} -> {r['cli']['images_per_s']:.1f} images/s; server "
                   f"{r['serve']['ok_per_s']:.1f} answers/s ({r['serve']['statuses']}, "
                   f"p50 {r['serve']['p50_ms']:.0f} ms, "
                   f"p99 {r['serve']['p99_ms']:.0f} ms); ratio {100 * r['ratio']:.0f}%")
    for key in ("serve", "serve_small_queue"):
        r = report[key]
        out.append(f"{r['label']}: {r['server_command']}: {r['clients']} clients x {r['requests_per_client']} "
                   f"requests in {r['wall_s']:.1f} s: statuses {r['statuses']}, {r['ok_per_s']:.1f} answers/s, "
                   f"p50 {r['p50_ms']:.1f} ms, p90 {r['p90_ms']:.1f} ms, p99 {r['p99_ms']:.1f} ms, "
                   f"max {r['max_ms']:.1f} ms; Retry-After {r['retry_after_values']}; RSS MB first "
                   f"{r['rss_mb']['first']:.0f}, max {r['rss_mb']['max']:.0f}, last {r['rss_mb']['last']:.0f} "
                   f"(mean of first/last third {r['rss_mb']['mean_first_third']:.0f}/"
                   f"{r['rss_mb']['mean_last_third']:.0f}, {r['rss_mb']['samples']} samples); server exit "
                   f"{r['server_exit']}")
        out.append("  " + r["metrics"].replace("\n", "\n  "))
        out.append("  server: " + " | ".join(r["server_stderr"]))
    out.append(f"overall: CLI {report['cli_images_per_s']:.1f} images/s, server {report['serve']['ok_per_s']:.1f} "
               f"answers/s: {100 * report['throughput_vs_cli']:.0f}% of the CLI; p99/p50 {report['p99_over_p50']:.2f}")
    text = "\n".join(out) + "\n"
    (OUT_DIR / f"{stamp}_load.txt").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
