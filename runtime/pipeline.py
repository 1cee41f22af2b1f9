"""Overlap reading and writing with inference: a bounded prefetch thread and a bounded writer thread.

A folder or video run spends much of its time outside the network: decoding PNGs, resizing,
encoding the output PNGs and saving ``.npy`` files. ``Prefetch`` decodes and preprocesses the next
frames on a background thread, ``BackgroundWriter`` encodes and writes the finished ones on another,
and the caller runs the network on the main thread in between. OpenCV's decode/resize/encode and
onnxruntime release the GIL, so the three overlap on separate cores.

Guarantees:

* Order: items come out of ``Prefetch`` in the order of its source; writer tasks run in the order
  they were submitted (one thread each).
* Constant memory: both queues are bounded; the producer blocks while ``depth`` items wait, and
  ``submit`` blocks while ``depth`` tasks wait.
* Errors: an exception in a worker is raised on the main thread (the next ``next()``, ``submit``
  or ``close``), after the items before it. ``undemon.errors`` classes and ``KeyboardInterrupt``
  are re-raised as they are (their messages name the file); any other exception (``OSError``
  included) becomes ``error_class(f"{label}: ...")`` (``BadInputError`` for reading,
  ``OutputError`` for writing) so that the CLI prints one line naming the file.
* Interruption: leaving a ``with`` block by Ctrl-C (``KeyboardInterrupt``) stops the producer,
  drops the writer tasks that have not started and waits for the one that is running, so every
  output file is either complete or absent (writes go through ``undemon.atomic``) and each task
  (one frame's outputs) either ran to its end or not at all. Leaving it by an error still writes
  the outputs of the items before the error.
  ``sigterm_as_interrupt`` turns SIGTERM into ``KeyboardInterrupt`` for the same clean stop.

Example::

    with Prefetch(paths, read_image, label=str) as frames, BackgroundWriter() as writer:
        for path, image in zip(paths, frames):
            writer.submit(save, path, model(image), label=str(path))
"""

from __future__ import annotations

import contextlib
import queue
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from types import TracebackType
from typing import Any, Generic, TypeVar

import cv2

from undemon.errors import BadInputError, OutputError, UndemonError
from undemon.signals import interrupt_on_signals

__all__ = ["DEFAULT_DEPTH", "IO_OPENCV_THREADS", "Prefetch", "BackgroundWriter", "sigterm_as_interrupt",
           "opencv_threads"]

K = TypeVar("K")
T = TypeVar("T")

#: items decoded ahead / tasks waiting to be written (each is one frame: a few MB at 1242x375)
DEFAULT_DEPTH = 2
#: OpenCV threads during a run: decoding, resizing and encoding already run on their own threads
#: beside onnxruntime's, where OpenCV's thread pool would only compete for the cores
IO_OPENCV_THREADS = 1
_POLL_S = 0.05  # how often a blocked worker looks at its stop flag


def _surface(exc: BaseException, label: str, error_class: type[UndemonError]) -> BaseException:
    """The exception to raise on the main thread for ``exc``, raised by a worker on item ``label``.

    ``undemon.errors`` classes and non-``Exception`` ones (``KeyboardInterrupt``) pass through;
    anything else (``OSError`` included) becomes ``error_class("label: what happened")``.
    """
    if isinstance(exc, UndemonError) or not isinstance(exc, Exception):
        if label:
            exc.add_note(f"(while processing {label})")
        return exc
    what = str(exc) if isinstance(exc, OSError) else f"{type(exc).__name__}: {exc}"
    wrapped = error_class(f"{label or 'worker thread'}: {what}")
    wrapped.__cause__ = exc
    return wrapped


class Prefetch(Iterator[T], Generic[T]):
    """``load(key)`` for each key of ``keys``, computed on a background thread up to ``depth`` ahead.

    Iterating the prefetcher yields the results in the order of ``keys``. ``keys`` itself is also
    iterated on the worker thread (a generator that decodes video frames runs there too). With
    ``workers`` > 1, ``load`` runs on that many threads at once (it must be thread-safe; the
    results still come out in order, at most ``depth`` + 1 keys are in flight).

    Args:
        keys: what to load (paths, frames, ...); any iterable.
        load: the work per key (decode, resize); default: the key itself.
        depth: results kept ready at most (>= 1); the worker blocks beyond that.
        label: ``label(key)`` names the key in error messages (a file name).
        error_class: the ``undemon.errors`` class for unexpected exceptions in ``load``.
        workers: threads running ``load``.
    """

    def __init__(self, keys: Iterable[K], load: Callable[[K], T] | None = None, *, depth: int = DEFAULT_DEPTH,
                 label: Callable[[K], str] = str, error_class: type[UndemonError] = BadInputError,
                 workers: int = 1, name: str = "undemon-prefetch") -> None:
        if depth < 1 or workers < 1:
            raise ValueError(f"depth and workers must be >= 1, got {depth} and {workers}")
        self._keys = keys
        self._load = load
        self._pool = ThreadPoolExecutor(workers, thread_name_prefix=name) if workers > 1 and load else None
        self._label = label
        self._error_class = error_class
        self._queue: queue.Queue[tuple[str, Any]] = queue.Queue(maxsize=depth)
        self._stop = threading.Event()
        self._done = False
        self._thread = threading.Thread(target=self._work, name=name, daemon=True)
        self._thread.start()

    def _put(self, entry: tuple[str, Any]) -> bool:
        """Put ``entry``, waiting while the queue is full; False once stopped."""
        while not self._stop.is_set():
            try:
                self._queue.put(entry, timeout=_POLL_S)
                return True
            except queue.Full:
                continue
        return False

    def _work(self) -> None:
        iterator = iter(())
        label = ""
        try:
            iterator = iter(self._keys)
            for key in iterator:
                if self._stop.is_set():
                    return
                label = ""
                if self._pool is not None:
                    label = self._label(key)
                    entry: tuple[str, Any] = ("future", (label, self._pool.submit(self._load, key)))
                elif self._load is not None:
                    label = self._label(key)
                    entry = ("item", self._load(key))
                else:
                    entry = ("item", key)
                if not self._put(entry):
                    return
            self._put(("end", None))
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread
            self._put(("error", _surface(exc, label, self._error_class)))
        finally:
            close = getattr(iterator, "close", None)
            if close is not None:
                with contextlib.suppress(Exception):
                    close()

    def __iter__(self) -> Prefetch[T]:
        return self

    def __next__(self) -> T:
        if self._done:
            raise StopIteration
        while True:
            try:
                kind, value = self._queue.get(timeout=_POLL_S)
                break
            except queue.Empty:
                if not self._thread.is_alive() and self._queue.empty():  # died without a word: never hang
                    self._done = True
                    raise RuntimeError(f"{self._thread.name}: worker thread ended unexpectedly") from None
        if kind == "item":
            return value
        if kind == "future":
            label, future = value
            error = future.exception()  # waits (Ctrl-C here is the main thread's own)
            if error is None:
                return future.result()
            self._done = True
            raise _surface(error, label, self._error_class)
        self._done = True
        if kind == "error":
            raise value
        raise StopIteration

    def close(self) -> None:
        """Stop the worker (it finishes the item in hand) and wait for it."""
        self._done = True
        self._stop.set()
        self._drain()
        self._thread.join()
        self._drain()
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)

    def _drain(self) -> None:
        with contextlib.suppress(queue.Empty):
            while True:
                kind, value = self._queue.get_nowait()
                if kind == "future":
                    value[1].cancel()

    def __enter__(self) -> Prefetch[T]:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


class BackgroundWriter:
    """Run output tasks (encode + write) in submission order on one background thread.

    ``submit`` blocks while ``depth`` tasks wait. The first failing task stops the writer: later
    tasks are dropped and its exception is raised by the next ``submit`` or by ``close``.
    As a context manager: a normal exit waits for every task (``close``), and so does an exit by
    an error (the outputs of the items before it are written; the error in flight wins over the
    writer's); an exit by ``KeyboardInterrupt`` (or another non-``Exception``) drops the waiting
    tasks and waits only for the running one (``abort``), or with ``finish_on_interrupt`` runs the
    few waiting ones too (at most ``depth``: what was computed is written; a second interrupt
    while they run aborts).

    Args:
        depth: tasks waiting at most (>= 1).
        error_class: the ``undemon.errors`` class for unexpected exceptions in a task.
    """

    def __init__(self, depth: int = DEFAULT_DEPTH, *, error_class: type[UndemonError] = OutputError,
                 name: str = "undemon-writer", finish_on_interrupt: bool = False) -> None:
        if depth < 1:
            raise ValueError(f"depth must be >= 1, got {depth}")
        self._finish_on_interrupt = finish_on_interrupt
        self._error_class = error_class
        self._queue: queue.Queue[tuple[Callable[..., Any], tuple[Any, ...], str] | None] = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._discard = threading.Event()
        self._closed = False
        self.completed = 0
        self._thread = threading.Thread(target=self._work, name=name, daemon=True)
        self._thread.start()

    def _work(self) -> None:
        while True:
            task = self._queue.get()
            if task is None:
                return
            if self._error is not None or self._discard.is_set():
                continue
            fn, args, label = task
            try:
                fn(*args)
                self.completed += 1
            except BaseException as exc:  # noqa: BLE001 - handed to the main thread
                self._error = _surface(exc, label, self._error_class)

    def _raise_error(self) -> None:
        if self._error is not None:
            error, self._error = self._error, None
            self._closed = True
            self._discard.set()
            raise error

    def submit(self, fn: Callable[..., Any], *args: Any, label: str = "") -> None:
        """Queue ``fn(*args)``; ``label`` (the output's name) appears in error messages.

        Raises the exception of an earlier task that failed.
        """
        if self._closed:
            raise RuntimeError("BackgroundWriter.submit after close")
        self._raise_error()
        while True:
            try:
                self._queue.put((fn, args, label), timeout=_POLL_S)
                return
            except queue.Full:
                self._raise_error()
                if not self._thread.is_alive():
                    raise RuntimeError(f"{self._thread.name}: writer thread ended unexpectedly") from None

    def _finish(self) -> None:
        if self._thread.is_alive():
            self._queue.put(None)  # never blocks for long: the worker keeps draining
            self._thread.join()

    def close(self) -> None:
        """Wait until every task has run; raise the exception of a task that failed."""
        if not self._closed:
            self._closed = True
            try:
                self._finish()
            except BaseException:  # Ctrl-C while waiting: stop at the running task
                self.abort()
                raise
        self._raise_error()

    def abort(self) -> None:
        """Drop the tasks that have not started, wait for the running one; errors are dropped."""
        self._closed = True
        self._discard.set()
        with contextlib.suppress(queue.Empty):
            while True:
                self._queue.get_nowait()
        self._finish()
        self._error = None

    def __enter__(self) -> BackgroundWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        elif issubclass(exc_type, Exception) or self._finish_on_interrupt:
            with contextlib.suppress(Exception):
                self.close()
        else:
            self.abort()


def sigterm_as_interrupt() -> contextlib.AbstractContextManager[None]:
    """SIGTERM raises ``KeyboardInterrupt`` within the block (``undemon.signals.interrupt_on_signals``)."""
    return interrupt_on_signals()


@contextlib.contextmanager
def opencv_threads(n: int | None) -> Iterator[None]:
    """Within the block, OpenCV uses ``n`` threads (process-wide); None leaves it as it is."""
    if n is None:
        yield
        return
    before = cv2.getNumThreads()
    cv2.setNumThreads(int(n))
    try:
        yield
    finally:
        cv2.setNumThreads(before)
