"""A bounded queue in front of a fixed number of inference workers.

Each worker owns one loaded ``undemon.runtime.api.Model`` (a backend session runs one request at
a time) and runs jobs on a thread of its own (decoding, the networks and encoding release the
GIL). A request waits in the queue for a free worker; when ``queue_size`` requests already wait,
``QueueFull`` is raised at once (the app answers 503 with ``Retry-After``): never an unbounded
backlog.
"""

from __future__ import annotations

import asyncio
import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

__all__ = ["InferencePool", "QueueFull"]

T = TypeVar("T")


class QueueFull(Exception):
    """Every worker is busy and the queue is full; ``retry_after`` in whole seconds."""

    def __init__(self, retry_after: int) -> None:
        super().__init__(f"server busy: the queue is full; retry in {retry_after} s")
        self.retry_after = retry_after


class InferencePool:
    """``await pool.run(job)`` runs ``job(model)`` on a free worker's thread.

    Args:
        models: one loaded model per worker.
        queue_size: how many requests may wait for a worker.
    """

    def __init__(self, models: list[Any], queue_size: int) -> None:
        if not models:
            raise ValueError("an inference pool needs at least one model")
        self.models = list(models)
        self.queue_size = int(queue_size)
        self._executor = ThreadPoolExecutor(max_workers=len(self.models), thread_name_prefix="undemon-infer")
        self._free: asyncio.Queue[Any] | None = None
        self.waiting = 0  # requests in the queue
        self.busy = 0  # workers running a job
        self.rejected = 0
        self._mean_s = 0.05  # running mean of a job's time (for Retry-After)

    @property
    def workers(self) -> int:
        return len(self.models)

    def _queue(self) -> asyncio.Queue[Any]:
        if self._free is None:
            self._free = asyncio.Queue()
            for m in self.models:
                self._free.put_nowait(m)
        return self._free

    def retry_after(self) -> int:
        """Seconds until the queue has likely drained (at least 1)."""
        return max(1, math.ceil(self._mean_s * (self.waiting + self.busy) / self.workers))

    def check(self) -> None:
        """Raise ``QueueFull`` when a new request would not fit (cheap: before reading a body)."""
        if self.busy >= self.workers and self.waiting >= self.queue_size:
            self.rejected += 1
            raise QueueFull(self.retry_after())

    async def run(self, job: Callable[[Any], T]) -> T:
        """``job(model)`` on a worker thread; ``QueueFull`` when it does not fit."""
        free = self._queue()
        if free.empty() or self.waiting:
            self.check()
        self.waiting += 1
        try:
            model = await free.get()
        finally:
            self.waiting -= 1
        self.busy += 1
        loop = asyncio.get_running_loop()
        start = time.perf_counter()

        def release(_future: object) -> None:  # on the worker thread, when the job is over
            loop.call_soon_threadsafe(self._release, model, time.perf_counter() - start)

        future = self._executor.submit(job, model)
        # registered before wrap_future's own callback: the model is back in the queue before the
        # caller resumes (a request right after an answer finds it free)
        future.add_done_callback(release)
        return await asyncio.wrap_future(future)

    def _release(self, model: Any, seconds: float) -> None:
        self.busy -= 1
        self._mean_s = 0.9 * self._mean_s + 0.1 * seconds
        self._queue().put_nowait(model)

    def close(self) -> None:
        """Wait for running jobs and stop the threads."""
        self._executor.shutdown(wait=True)
