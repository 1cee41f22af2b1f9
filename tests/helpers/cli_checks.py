"""Running a click command in-process and checking its one-line error (tests/conftest.py puts
this folder on sys.path)."""

from __future__ import annotations

from typing import Any

import click
from click.testing import CliRunner, Result

__all__ = ["run", "one_line_error"]


def run(main: click.Command, *args: Any) -> Result:
    """Invoke ``main`` with ``args`` (converted to str) in click's runner."""
    return CliRunner().invoke(main, [str(a) for a in args])


def one_line_error(res: Result, code: int, *needles: str) -> str:
    """The single ``error:`` line of a failed run; asserts exit code, no traceback, the needles."""
    assert res.exit_code == code, res.output
    errors = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "Traceback" not in res.output, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    for needle in needles:
        assert needle in errors[0], (needle, errors[0])
    return errors[0]
