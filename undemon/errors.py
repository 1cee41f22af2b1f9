"""Exceptions that the command-line tools turn into one-line messages and exit codes.

Library code raises these with a message that names the file and the problem; the CLI
layer (``undemon.cli.common.run_cli``) prints ``error: <message>`` and exits with
``exit_code``, never a traceback.
"""

from __future__ import annotations

__all__ = ["UndemonError", "BadInputError", "ModelError", "OutputError", "DivergenceError"]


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
