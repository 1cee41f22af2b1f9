"""``python -m undemon``: the undemon commands and what each does (``--version``: the version).

The list is the package's console scripts (pyproject.toml ``[project.scripts]``), each with the
first line of its ``--help``; nothing heavy is imported (no torch).
"""

from __future__ import annotations

import importlib
import sys
from importlib.metadata import PackageNotFoundError, distribution

from undemon import __version__

__all__ = ["commands", "main"]


def commands() -> list[tuple[str, str]]:
    """(command name, one-line description) of every ``undemon-*`` console script, by name."""
    try:
        scripts = [ep for ep in distribution("undemon").entry_points if ep.group == "console_scripts"]
    except PackageNotFoundError:  # run from a source tree that was never installed
        return []
    out = []
    for ep in sorted(scripts, key=lambda e: e.name):
        module, _, attr = ep.value.partition(":")
        command = getattr(importlib.import_module(module), attr)
        out.append((ep.name, command.get_short_help_str(limit=120)))
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args and args[0] == "--version":
        print(f"undemon {__version__}")
        return 0
    found = commands()
    print(f"undemon {__version__}: unsupervised monocular metric depth and ego-motion (UnDEMoN)\n")
    if not found:
        print("no commands installed: pip install -e . (or pip install undemon)")
        return 1
    print("commands (each takes --help and --version):")
    width = max(len(name) for name, _ in found)
    for name, text in found:
        print(f"  {name.ljust(width)}  {text}")
    if args and args[0] not in ("-h", "--help"):
        print(f"\nunknown argument {args[0]!r}: run one of the commands above", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
