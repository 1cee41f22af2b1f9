"""Exceptions that the command-line tools turn into one-line messages and exit codes.

Library code raises these with a message that names the file and the problem; the CLI
layer (``undemon.cli.common.run_cli``) prints ``error: <message>`` and exits with
``exit_code``, never a traceback.
"""

from __future__ import annotations

import re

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


#: lines of a library's message that only say where in its sources it was raised (OpenVINO:
#: "Exception from src/inference/src/cpp/core.cpp:84:", "Check '...' failed at src/...cpp:561:")
_SOURCE_LOCATION = re.compile(r"^(Exception from \S+:\d+:?|Check '.*' failed at \S+:\d+:?)$")


def first_line(exc: BaseException | str, limit: int = FIRST_LINE_LIMIT) -> str:
    """The first informative line of ``exc``'s message (or of a string), cut to ``limit``
    characters with ``...``; the exception's class name when the message is empty.

    Lines that only name a source location (OpenVINO's ``Exception from src/...cpp:84:``) are
    skipped, and a line ending in ``:`` is joined with the one after it, the detail it
    introduces. For quoting a library's exception (onnxruntime, OpenVINO, torch, onnx) inside one
    ``error:`` line.
    """
    text = str(exc)
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    useful = [ln for ln in lines if not _SOURCE_LOCATION.match(ln)] or lines
    if not useful:
        return type(exc).__name__ if isinstance(exc, BaseException) else ""
    line = useful[0]
    if line.endswith(":") and len(useful) > 1:
        line = f"{line} {useful[1]}"
    return line if len(line) <= limit else line[: max(limit - 3, 0)] + "..."
