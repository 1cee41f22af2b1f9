"""onnxruntime's profiler, summarised: where the time of one model run goes (by op type and node)."""

from __future__ import annotations

import json
import os
import re
import tempfile
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import onnxruntime as ort

from undemon.runtime.session import session_options

__all__ = ["ProfileSummary", "profile_model"]


@dataclass(frozen=True)
class ProfileSummary:
    """Mean kernel time per run (ms): ``by_op`` and ``by_node`` (largest first), their total."""

    file: str
    runs: int
    total_ms: float
    by_op: list[tuple[str, float]]
    by_node: list[tuple[str, str, float]]

    def lines(self, top: int = 8) -> list[str]:
        """A short text report."""
        out = [f"{self.file}: {self.total_ms:.1f} ms of kernels per run (mean of {self.runs}); by op type:"]
        out += [f"  {op:24s} {ms:7.2f} ms  {100 * ms / self.total_ms:5.1f}%" for op, ms in self.by_op[:top]]
        out.append("  slowest nodes:")
        out += [f"  {ms:7.2f} ms  {op:14s} {name}" for name, op, ms in self.by_node[:top]]
        return out

    def as_dict(self, top: int = 12) -> dict[str, object]:
        """JSON-ready fields (top entries only)."""
        return {"file": self.file, "runs": self.runs, "total_ms": self.total_ms,
                "by_op": [{"op": o, "ms": m} for o, m in self.by_op[:top]],
                "by_node": [{"node": n, "op": o, "ms": m} for n, o, m in self.by_node[:top]]}


def profile_model(path: str | os.PathLike[str], threads: int, runs: int = 10, warmup: int = 2) -> ProfileSummary:
    """Run the model ``warmup + runs`` times with profiling on (undemon's session settings) and
    aggregate the kernel events of the last ``runs`` runs."""
    p = Path(path)
    with tempfile.TemporaryDirectory(prefix="undemon-profile-") as tmp:
        opts = session_options(threads)
        session = ort.InferenceSession(str(p), opts, providers=["CPUExecutionProvider"])
        inp = session.get_inputs()[0]
        feed = {inp.name: np.random.default_rng(0).random(inp.shape, dtype=np.float32)}
        for _ in range(warmup):
            session.run(None, feed)
        opts.enable_profiling = True
        opts.profile_file_prefix = str(Path(tmp) / "ort")
        session = ort.InferenceSession(str(p), opts, providers=["CPUExecutionProvider"])
        for _ in range(warmup):
            session.run(None, feed)
        session.run(None, feed)  # the profile starts at the first run; skip warm-up runs below
        for _ in range(runs):
            session.run(None, feed)
        events = json.loads(Path(session.end_profiling()).read_text(encoding="utf-8"))
    run_starts = sorted(e["ts"] for e in events if e.get("cat") == "Session" and e.get("name") == "model_run")
    first = run_starts[-runs] if len(run_starts) >= runs else 0
    by_op: Counter[str] = Counter()
    by_node: Counter[tuple[str, str]] = Counter()
    for e in events:
        if e.get("cat") != "Node" or not e.get("name", "").endswith("_kernel_time") or e["ts"] < first:
            continue
        op = e.get("args", {}).get("op_name", "?")
        name = re.sub(r"(_token_\d+)?_kernel_time$", "", e["name"])
        by_op[op] += e["dur"]
        by_node[(name, op)] += e["dur"]
    scale = 1.0 / (1000.0 * runs)
    total = sum(by_op.values()) * scale
    return ProfileSummary(p.name, runs, total, [(o, d * scale) for o, d in by_op.most_common()],
                          [(n, o, d * scale) for (n, o), d in by_node.most_common()])
