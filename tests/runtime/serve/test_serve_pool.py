"""The bounded queue in front of the inference workers: a full queue refuses at once (QueueFull
with a Retry-After), it never grows, and a worker's model is lent to one job at a time."""

from __future__ import annotations

import asyncio
import threading

import pytest

from undemon.runtime.serve.pool import InferencePool, QueueFull


def test_full_queue_refuses_and_recovers() -> None:
    async def scenario() -> None:
        pool = InferencePool(["model-a"], queue_size=1)
        gate = threading.Event()
        started = threading.Event()

        def blocking(model: str) -> str:
            started.set()
            gate.wait(10)
            return model

        first = asyncio.ensure_future(pool.run(blocking))
        while not started.is_set():
            await asyncio.sleep(0.005)
        second = asyncio.ensure_future(pool.run(lambda m: m + " second"))  # waits in the queue
        await asyncio.sleep(0.02)
        assert (pool.busy, pool.waiting) == (1, 1)
        with pytest.raises(QueueFull) as info:
            await pool.run(lambda m: m)
        assert info.value.retry_after >= 1 and pool.rejected == 1
        with pytest.raises(QueueFull):
            pool.check()
        gate.set()
        assert await first == "model-a" and await second == "model-a second"
        assert (pool.busy, pool.waiting) == (0, 0)
        assert await pool.run(lambda m: m) == "model-a"  # room again
        pool.close()

    asyncio.run(scenario())


def test_each_model_runs_one_job_at_a_time() -> None:
    async def scenario() -> None:
        pool = InferencePool(["a", "b"], queue_size=64)
        active: dict[str, int] = {"a": 0, "b": 0}
        most = {"a": 0, "b": 0}
        lock = threading.Lock()

        def job(model: str) -> None:
            with lock:
                active[model] += 1
                most[model] = max(most[model], active[model])
            threading.Event().wait(0.002)
            with lock:
                active[model] -= 1

        await asyncio.gather(*(pool.run(job) for _ in range(40)))
        assert most == {"a": 1, "b": 1}
        pool.close()

    asyncio.run(scenario())


def test_an_error_in_a_job_returns_the_model() -> None:
    async def scenario() -> None:
        pool = InferencePool(["a"], queue_size=0)

        def bad(model: str) -> None:
            raise ValueError("boom")

        with pytest.raises(ValueError):
            await pool.run(bad)
        assert await pool.run(lambda m: m) == "a" and pool.busy == 0
        pool.close()

    asyncio.run(scenario())
