"""SIGTERM (and SIGINT) as ``KeyboardInterrupt``: the one clean-stop convention (torch-free).

Inside ``interrupt_on_signals()`` a SIGTERM (``kill``, ``timeout``, a container stop) raises
``KeyboardInterrupt`` on the main thread exactly like Ctrl-C, so ``with`` blocks and
``undemon.atomic`` remove partial files and jobs keep what they finished. Only default
handlers are replaced (a handler someone else installed stays), nothing happens off the main
thread, and the previous handlers are restored on exit.

Example::

    received: list[int] = []
    with interrupt_on_signals(received):
        run()          # SIGTERM -> KeyboardInterrupt; received == [signal.SIGTERM]
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

__all__ = ["interrupt_on_signals"]


@contextlib.contextmanager
def interrupt_on_signals(received: list[int] | None = None) -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM raise ``KeyboardInterrupt`` (main thread, default handlers only).

    Args:
        received: when given, the number of each signal caught is appended to it.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def handler(signum: int, _frame: FrameType | None) -> None:
        if received is not None:
            received.append(signum)
        raise KeyboardInterrupt

    for s, old in previous.items():
        if old in (signal.SIG_DFL, signal.default_int_handler):  # leave handlers others installed
            signal.signal(s, handler)
    try:
        yield
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
