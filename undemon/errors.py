"""Exceptions that the command-line tools turn into one-line messages and exit codes.

Library code raises these with a message that names the file and the problem; the CLI
layer (``undemon.cli.common.run_cli``) prints ``error: <message>`` and exits with
``exit_code``, never a traceback.
"""

from __future__ import annotations

__all__ = ["UndemonError", "BadInputError", "ModelError", "OutputError", "DivergenceError", "first_line",
           "FIRST_LINE_LIMIT"]


class UndemonError(Exception):
    """Base class of every error the CLI reports as one line; exit code 1."""

    exit_code: int = 1


class BadInputError(UndemonError, ValueError):
    """An input file, folder, flag value or calibration that cannot be used; exit code 2."""

    exit_code = 2


class ModelError(BadInputError):
    """A model bundle or checkpoint that is missing, corrupt, of the wrong kind or too new; exit 2."""


class OutputError(UndemonError):
    """An output location that cannot be written; exit code 3."""

    exit_code = 3


class DivergenceError(UndemonError):
    """Training produced a non-finite loss; the last good checkpoint is kept; exit code 4."""

    exit_code = 4


#: the longest a quoted third-party message gets in one of our one-line errors (characters)
FIRST_LINE_LIMIT = 200


def first_line(exc: BaseException | str, limit: int = FIRST_LINE_LIMIT) -> str:
    """The first non-empty line of ``exc``'s message (or of a string), cut to ``limit`` characters
    with ``...``; the exception's class name when the message is empty.

    For quoting a library's exception (onnxruntime, torch, onnx) inside one ``error:`` line.
    """
    text = str(exc)
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    if not lines:
        return type(exc).__name__ if isinstance(exc, BaseException) else ""
    line = lines[0]
    return line if len(line) <= limit else line[: max(limit - 3, 0)] + "..."
