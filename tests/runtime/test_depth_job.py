"""runtime/depth_job.py: how many threads decode a folder's images."""

from __future__ import annotations

from undemon.runtime.depth_job import DECODE_WORKERS, decode_workers


def test_two_cores_decode_on_one_thread_more_cores_on_two() -> None:
    assert DECODE_WORKERS == 2
    assert [decode_workers(c) for c in (1, 2, 3, 4, 16)] == [1, 1, 2, 2, 2]
    assert decode_workers() in (1, 2)
