"""Prefetch / writer threads: order, bounded queues, errors on the main thread, clean stops."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.atomic import atomic_write_bytes, is_temp_file
from undemon.errors import BadInputError, OutputError
from undemon.runtime.image import read_image
from undemon.runtime.pipeline import BackgroundWriter, Prefetch, opencv_threads, sigterm_as_interrupt


def _jitter(i: int) -> float:
    return ((i * 7919) % 5) * 0.002  # 0..8 ms, uneven, so a reordering would show


@pytest.mark.parametrize("workers", [1, 3])
def test_prefetch_keeps_order_and_runs_on_other_threads(workers: int) -> None:
    threads: set[str] = set()
    running, most = [0], [0]
    lock = threading.Lock()

    def load(i: int) -> int:
        with lock:
            running[0] += 1
            most[0] = max(most[0], running[0])
        time.sleep(_jitter(i) + 0.002)
        threads.add(threading.current_thread().name)
        with lock:
            running[0] -= 1
        return i * i

    with Prefetch(range(40), load, depth=3, workers=workers) as items:
        got = list(items)
    assert got == [i * i for i in range(40)]
    assert threading.current_thread().name not in threads and all(t.startswith("undemon-prefetch") for t in threads)
    assert len(threads) == workers and most[0] == workers  # the loads overlapped, never more than `workers`


def test_writer_runs_tasks_in_submission_order() -> None:
    done: list[int] = []

    def task(i: int) -> None:
        time.sleep(_jitter(i))
        done.append(i)

    with BackgroundWriter(depth=2) as writer:
        for i in range(30):
            writer.submit(task, i, label=f"task {i}")
    assert done == list(range(30)) and writer.completed == 30


@pytest.mark.parametrize("workers", [1, 2])
def test_prefetch_is_bounded_the_producer_blocks(workers: int) -> None:
    produced: list[int] = []

    def keys():  # endless source
        i = 0
        while True:
            produced.append(i)
            yield i
            i += 1

    with Prefetch(keys(), lambda i: i, depth=2, workers=workers) as items:
        time.sleep(0.3)
        assert len(produced) <= 2 + 1  # two waiting in the queue, one in the worker's hand
        assert [next(items) for _ in range(5)] == [0, 1, 2, 3, 4]
        time.sleep(0.3)
        assert len(produced) <= 5 + 2 + 1
    assert not items._thread.is_alive()  # closing stopped the endless producer


def test_an_error_in_the_main_thread_still_writes_the_items_before_it() -> None:
    done: list[int] = []

    def task(i: int) -> None:
        time.sleep(0.02)
        done.append(i)

    with pytest.raises(BadInputError, match="frame 4"):
        with BackgroundWriter(depth=3) as writer:
            for i in range(4):
                writer.submit(task, i)
            raise BadInputError("frame 4: mixed sizes")
    assert done == [0, 1, 2, 3]


def test_writer_is_bounded_submit_blocks() -> None:
    release = threading.Event()
    started: list[int] = []

    def task(i: int) -> None:
        started.append(i)
        release.wait(5)

    writer = BackgroundWriter(depth=2)
    for i in range(3):  # one running, two waiting
        writer.submit(task, i)
    blocked = threading.Thread(target=writer.submit, args=(task, 3))
    blocked.start()
    blocked.join(0.3)
    assert blocked.is_alive() and started == [0]  # the fourth submit waits for room
    release.set()
    blocked.join(5)
    assert not blocked.is_alive()
    writer.close()
    assert started == [0, 1, 2, 3]


@pytest.mark.parametrize("workers", [1, 2])
def test_read_error_surfaces_after_the_good_items_with_the_file_name(tmp_path: Path, workers: int) -> None:
    paths = []
    for i in range(4):
        p = tmp_path / f"f{i}.png"
        cv2.imwrite(str(p), np.full((8, 8, 3), i, np.uint8))
        paths.append(p)
    paths[2].write_bytes(b"not a png")
    seen = []
    with pytest.raises(BadInputError, match=r"f2\.png: not a readable image"):
        with Prefetch(paths, read_image, label=str, workers=workers) as items:
            for image in items:
                seen.append(int(image[0, 0, 0]))
    assert seen == [0, 1]


def test_unexpected_worker_errors_become_one_line_errors_naming_the_item(tmp_path: Path) -> None:
    def load(name: str) -> str:
        if name == "b.png":
            raise ZeroDivisionError("boom")
        return name

    for workers in (1, 2):
        with pytest.raises(BadInputError, match=r"^b\.png: ZeroDivisionError: boom$"):
            with Prefetch(["a.png", "b.png", "c.png"], load, label=str, workers=workers) as items:
                assert next(items) == "a.png"
                next(items)

    def fail(path: Path) -> None:
        raise PermissionError(13, "Permission denied", str(path))

    ran: list[str] = []
    start = time.perf_counter()
    with pytest.raises(OutputError, match=r"^outputs of x\.png: .*Permission denied: .*x_depth\.npy"):
        with BackgroundWriter(depth=1) as writer:
            writer.submit(fail, tmp_path / "x_depth.npy", label="outputs of x.png")
            for name in ("y", "z", "w"):  # a later submit (or the close) raises it; later tasks never run
                writer.submit(ran.append, name, label=name)
    assert time.perf_counter() - start < 2  # no hang
    assert ran == []


def test_interrupt_drops_waiting_writes_and_leaves_no_partial_file(tmp_path: Path) -> None:
    gate, started = threading.Event(), threading.Event()

    def write(name: str) -> None:
        started.set()
        gate.wait(5)
        atomic_write_bytes(tmp_path / name, b"x" * 1_000_000)

    with pytest.raises(KeyboardInterrupt):
        with BackgroundWriter(depth=3) as writer:
            for name in ("a.bin", "b.bin", "c.bin", "d.bin"):
                writer.submit(write, name)
            assert started.wait(5)
            threading.Timer(0.2, gate.set).start()  # the running write completes during the abort
            raise KeyboardInterrupt
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["a.bin"]  # the running task finished, the waiting ones were dropped
    assert (tmp_path / "a.bin").stat().st_size == 1_000_000
    assert not [p for p in tmp_path.iterdir() if is_temp_file(p)]


def test_finish_on_interrupt_writes_what_was_computed_before_it(tmp_path: Path) -> None:
    gate = threading.Event()

    def write(name: str) -> None:
        gate.wait(5)
        atomic_write_bytes(tmp_path / name, name.encode())

    with pytest.raises(KeyboardInterrupt):
        with BackgroundWriter(depth=3, finish_on_interrupt=True) as writer:
            for name in ("a.bin", "b.bin", "c.bin", "d.bin"):
                writer.submit(write, name)
            threading.Timer(0.2, gate.set).start()
            raise KeyboardInterrupt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin", "b.bin", "c.bin", "d.bin"]  # in order, all


def test_sigterm_becomes_keyboard_interrupt_and_handlers_are_restored() -> None:
    before = signal.getsignal(signal.SIGTERM)
    if before != signal.SIG_DFL:
        pytest.skip("SIGTERM has a handler in this process; sigterm_as_interrupt leaves it alone")
    with pytest.raises(KeyboardInterrupt):
        with sigterm_as_interrupt():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(2)  # interrupted long before
    assert signal.getsignal(signal.SIGTERM) == before
    n = cv2.getNumThreads()
    with opencv_threads(1):
        assert cv2.getNumThreads() == 1
    assert cv2.getNumThreads() == n
