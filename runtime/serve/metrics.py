"""Prometheus text metrics (no client library): requests and errors by path and status, a latency
histogram, the queue depth, busy workers, rejections and client disconnects."""

from __future__ import annotations

import time
from collections import Counter
from typing import Any

__all__ = ["Metrics", "MetricsMiddleware", "BUCKETS_S", "route_label"]

#: latency histogram buckets (seconds)
BUCKETS_S = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0)
#: paths counted by name; any other path is counted as "other" (no label per URL)
KNOWN_PATHS = ("/depth", "/odometry", "/odometry/stream", "/healthz", "/readyz", "/metrics", "/", "/docs",
               "/openapi.json", "/samples")
#: the status recorded for a client that went away before its answer (nginx's convention)
CLIENT_GONE = 499


def route_label(path: str) -> str:
    """The ``path`` label of a request path."""
    if path.startswith("/static/"):
        return "/static"
    if path.startswith("/samples/"):
        return "/samples"
    return path if path in KNOWN_PATHS else "other"


class Metrics:
    """Counters of the service (read by ``/metrics``; the pool gives the queue gauges)."""

    def __init__(self) -> None:
        self.requests: Counter[tuple[str, int]] = Counter()
        self.buckets: Counter[tuple[str, float]] = Counter()
        self.latency_sum: Counter[str] = Counter()
        self.latency_count: Counter[str] = Counter()
        self.in_flight = 0

    def observe(self, path: str, status: int, seconds: float) -> None:
        self.requests[(path, status)] += 1
        self.latency_sum[path] += seconds
        self.latency_count[path] += 1
        for b in BUCKETS_S:
            if seconds <= b:
                self.buckets[(path, b)] += 1

    def render(self, pool: Any) -> str:
        """The Prometheus text exposition."""
        lines = ["# HELP undemon_requests_total HTTP requests by path and status code.",
                 "# TYPE undemon_requests_total counter"]
        for (path, code), n in sorted(self.requests.items()):
            lines.append(f'undemon_requests_total{{path="{path}",code="{code}"}} {n}')
        lines += ["# HELP undemon_errors_total Answers with a status code >= 400 (499: client went away).",
                  "# TYPE undemon_errors_total counter"]
        errors: Counter[int] = Counter()
        for (_, code), n in self.requests.items():
            if code >= 400:
                errors[code] += n
        for code, n in sorted(errors.items()):
            lines.append(f'undemon_errors_total{{code="{code}"}} {n}')
        lines += ["# HELP undemon_request_duration_seconds Time from the request to the end of its answer.",
                  "# TYPE undemon_request_duration_seconds histogram"]
        for path in sorted(self.latency_count):
            for b in BUCKETS_S:
                lines.append(f'undemon_request_duration_seconds_bucket{{path="{path}",le="{b:g}"}} '
                             f'{self.buckets[(path, b)]}')
            lines.append(f'undemon_request_duration_seconds_bucket{{path="{path}",le="+Inf"}} '
                         f'{self.latency_count[path]}')
            lines.append(f'undemon_request_duration_seconds_sum{{path="{path}"}} {self.latency_sum[path]:.6f}')
            lines.append(f'undemon_request_duration_seconds_count{{path="{path}"}} {self.latency_count[path]}')
        lines += ["# HELP undemon_queue_depth Requests waiting for an inference worker.",
                  "# TYPE undemon_queue_depth gauge", f"undemon_queue_depth {pool.waiting}",
                  "# HELP undemon_queue_capacity Requests that may wait before 503.",
                  "# TYPE undemon_queue_capacity gauge", f"undemon_queue_capacity {pool.queue_size}",
                  "# HELP undemon_workers_busy Inference workers running a job.",
                  "# TYPE undemon_workers_busy gauge", f"undemon_workers_busy {pool.busy}",
                  "# HELP undemon_workers Inference workers.",
                  "# TYPE undemon_workers gauge", f"undemon_workers {pool.workers}",
                  "# HELP undemon_rejected_total Requests answered 503 because the queue was full.",
                  "# TYPE undemon_rejected_total counter", f"undemon_rejected_total {pool.rejected}",
                  "# HELP undemon_in_flight HTTP requests being handled.",
                  "# TYPE undemon_in_flight gauge", f"undemon_in_flight {self.in_flight}"]
        return "\n".join(lines) + "\n"


class MetricsMiddleware:
    """ASGI middleware: counts every HTTP request with its status and time (499 when the client
    disconnected before an answer was sent)."""

    def __init__(self, app: Any, metrics: Metrics) -> None:
        self.app = app
        self.metrics = metrics

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        start = time.perf_counter()
        status = {"code": CLIENT_GONE}

        async def send_wrapper(message: dict) -> None:
            if message["type"] == "http.response.start":
                status["code"] = int(message["status"])
            await send(message)

        self.metrics.in_flight += 1
        try:
            await self.app(scope, receive, send_wrapper)
        except Exception:
            status["code"] = 500 if status["code"] == CLIENT_GONE else status["code"]
            raise
        finally:
            self.metrics.in_flight -= 1
            self.metrics.observe(route_label(scope["path"]), status["code"], time.perf_counter() - start)
