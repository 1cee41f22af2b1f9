"""Shared helpers of the command-line tools: one-line errors with exit codes, a progress bar.

``run_cli`` turns ``undemon.errors.UndemonError`` into ``error: <message>`` on stderr and the
error's ``exit_code`` (OSError: exit 1; Ctrl-C: ``interrupted``, exit 130), so users never see
a traceback for a bad input or an interrupted run.

Example::

    @click.command()
    @click.argument("path")
    @run_cli
    def main(path: str) -> None:
        ...
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

import click

from undemon.errors import UndemonError

__all__ = ["run_cli", "progress", "fail"]

T = TypeVar("T")
F = TypeVar("F", bound=Callable[..., Any])


def fail(message: str, exit_code: int) -> None:
    """Print ``error: message`` on stderr and exit with ``exit_code``."""
    click.echo(f"error: {message}", err=True)
    sys.exit(exit_code)


def run_cli(fn: F) -> F:
    """Decorate a click command's function so library errors end in one line and an exit code."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except UndemonError as exc:
            fail(str(exc), exc.exit_code)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(130)
        except OSError as exc:
            where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
            fail(f"{exc.strerror or exc}{where}", 1)

    return wrapper  # type: ignore[return-value]


def progress(iterable: Iterable[T], total: int | None = None, label: str = "") -> Iterator[T]:
    """Yield from ``iterable`` while drawing a progress bar on stderr (plain lines without a TTY)."""
    with click.progressbar(iterable, length=total, label=label, file=sys.stderr, show_pos=True,
                           show_eta=True) as bar:
        yield from bar
