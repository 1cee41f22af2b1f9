"""Child processes that receive SIGINT as a terminal delivers it, however the test run was started."""

from __future__ import annotations

import signal

__all__ = ["default_sigint"]


def default_sigint() -> None:
    """``preexec_fn`` for ``subprocess.Popen``: a run started in the background (CI under `cmd &`)
    inherits SIGINT ignored; a user's terminal delivers it. Give the child the terminal's
    disposition so Ctrl-C is what we test."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
