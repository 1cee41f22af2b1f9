"""Shared helpers of the command-line tools: one-line errors with exit codes, a progress bar.

``run_cli`` turns ``undemon.errors.UndemonError`` into ``error: <message>`` on stderr (one line)
and the error's ``exit_code``, so users never see a traceback for a bad input or an interrupted
run. Other cases: OSError exit 1; MemoryError exit 1; any other exception ``error: internal error
...`` exit 1 (``UNDEMON_TRACEBACK=1`` shows the traceback instead). SIGINT (Ctrl-C) and SIGTERM
both raise ``KeyboardInterrupt`` in the command, so that it stops the same clean way (``with``
blocks and ``undemon.atomic`` remove partial files; odometry keeps the poses so far); the command
then prints ``interrupted (SIGINT)`` / ``interrupted (SIGTERM)`` and exits 130 / 143 (128 + signal;
a KeyboardInterrupt without a signal: ``interrupted``, 130).

Example::

    @click.command()
    @click.argument("path")
    @run_cli
    def main(path: str) -> None:
        ...
"""

from __future__ import annotations

import functools
import os
import signal
import sys
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import click

from undemon.errors import UndemonError
from undemon.signals import interrupt_on_signals

__all__ = ["run_cli", "progress", "fail", "check_output_files"]

# Native libraries print their own diagnostics on stderr (FFmpeg: "moov atom not found", OpenCV:
# "[ WARN:0@...]") for problems that the commands report themselves in one line. Quiet by default
# (read when OpenCV first uses them); set these variables in the environment to see them.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # AV_LOG_QUIET
os.environ.setdefault("OPENCV_LOG_LEVEL", "SILENT")

T = TypeVar("T")
F = TypeVar("F", bound=Callable[..., Any])


def fail(message: str, exit_code: int) -> None:
    """Print ``error: message`` on stderr (newlines folded into one line) and exit with ``exit_code``."""
    text = " ".join(part.strip() for part in str(message).splitlines() if part.strip())
    click.echo(f"error: {text}", err=True)
    sys.exit(exit_code)


def run_cli(fn: F) -> F:
    """Decorate a click command's function so library errors end in one line and an exit code."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        received: list[int] = []
        try:
            with interrupt_on_signals(received):
                return fn(*args, **kwargs)
        except UndemonError as exc:
            fail(str(exc), exc.exit_code)
        except KeyboardInterrupt:
            signum = received[0] if received else signal.SIGINT
            click.echo(f"interrupted ({signal.Signals(signum).name})" if received else "interrupted", err=True)
            sys.exit(128 + int(signum))
        except OSError as exc:
            where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
            fail(f"{exc.strerror or exc}{where}", 1)
        except MemoryError:
            fail("out of memory (try smaller images or fewer threads)", 1)
        except (click.exceptions.ClickException, click.exceptions.Abort, click.exceptions.Exit):
            raise
        except Exception as exc:  # a bug: one line unless asked for the traceback
            if os.environ.get("UNDEMON_TRACEBACK"):
                raise
            fail(f"internal error ({type(exc).__name__}: {exc}); rerun with UNDEMON_TRACEBACK=1 for the "
                 f"traceback and please report it", 1)

    return wrapper  # type: ignore[return-value]


def check_output_files(*paths: Path | None) -> None:
    """Prove, before any work, that each output file (None: not asked for) can be written.

    Raises:
        OutputError: (exit 3) a path is an existing folder, or its folder cannot be created or written.
    """
    from undemon.errors import OutputError
    from undemon.runtime.writers import check_output_dir

    for path in paths:
        if path is None:
            continue
        if Path(path).is_dir():
            raise OutputError(f"{path}: is a folder; give a file name for this output")
        check_output_dir(Path(path).parent)


def progress(iterable: Iterable[T], total: int | None = None, label: str = "") -> Iterator[T]:
    """Yield from ``iterable`` while drawing a progress bar on stderr (plain lines without a TTY)."""
    with click.progressbar(iterable, length=total, label=label, file=sys.stderr, show_pos=True,
                           show_eta=True) as bar:
        yield from bar
