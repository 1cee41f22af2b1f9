"""Wording shared by messages: counts that agree with their number (``counted(1, "frame")`` is
"1 frame", ``counted(3, "frame")`` "3 frames") and the install command of an extra."""

from __future__ import annotations

__all__ = ["counted", "install_hint"]


def counted(n: int | float, noun: str, plural: str | None = None) -> str:
    """``n`` and ``noun`` in the number ``n`` asks for (``plural`` default: ``noun + "s"``)."""
    return f"{n:g} {noun if n == 1 else (plural or noun + 's')}" if isinstance(n, float) else \
        f"{n} {noun if n == 1 else (plural or noun + 's')}"


def install_hint(extra: str) -> str:
    """How to install an optional extra (``train``, ...): no distribution is published under the
    name undemon, so it is installed from the checkout."""
    return f'pip install ".[{extra}]" in the undemon checkout'
