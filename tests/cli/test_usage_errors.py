"""Usage errors of every command (each script in pyproject.toml, each subcommand): an unknown
option, a missing argument or option, a bad option value. Each is one line on stderr,
``error: ... (see COMMAND --help)``, exit code 2, nothing on stdout: no usage block."""

from __future__ import annotations

import importlib
import tomllib
from pathlib import Path

import click
import pytest
from click.testing import CliRunner, Result

from undemon.cli.common import Command, Group

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
#: option types whose value "bogus" is always invalid
TYPED = (click.IntRange, click.FloatRange, click.Choice, type(click.INT), type(click.FLOAT))


def _main(script: str) -> click.Command:
    module, name = SCRIPTS[script].split(":")
    return getattr(importlib.import_module(module), name)


def _commands() -> list[tuple[str, list[str]]]:
    """(script, the subcommand's name or nothing) of every command a user can run."""
    out = []
    for script in sorted(SCRIPTS):
        main = _main(script)
        out += [(script, [sub]) for sub in sorted(main.commands)] if isinstance(main, click.Group) else [(script, [])]
    return out


def _command(script: str, sub: list[str]) -> click.Command:
    main = _main(script)
    return main.commands[sub[0]] if sub else main


def _run(script: str, args: list[str]) -> Result:
    return CliRunner().invoke(_main(script), args, prog_name=script)


def _one_line(res: Result, path: str, start: str) -> str:
    """The single stderr line of a usage error (exit 2, stdout empty)."""
    assert res.exit_code == 2, res.output
    assert res.stdout == "" and "Usage:" not in res.output and "Traceback" not in res.output, res.output
    lines = res.stderr.splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith(f"error: {start}") and lines[0].endswith(f" (see {path} --help)"), lines[0]
    return lines[0]


COMMANDS = _commands()
IDS = [" ".join([s, *sub]) for s, sub in COMMANDS]


def test_every_command_uses_the_one_line_classes() -> None:
    assert len(SCRIPTS) == 7 and len(COMMANDS) == 9
    for script in SCRIPTS:
        main = _main(script)
        assert isinstance(main, Group if isinstance(main, click.Group) else Command), script
    for script, sub in COMMANDS:
        assert isinstance(_command(script, sub), Command), (script, sub)


@pytest.mark.parametrize("script, sub", COMMANDS, ids=IDS)
def test_unknown_option(script: str, sub: list[str]) -> None:
    res = _run(script, [*sub, "--no-such-option"])
    _one_line(res, " ".join([script, *sub]), "no such option '--no-such-option'")


@pytest.mark.parametrize("script, sub", COMMANDS, ids=IDS)
def test_bad_option_value(script: str, sub: list[str]) -> None:
    option = next(p for p in _command(script, sub).params
                  if isinstance(p, click.Option) and isinstance(p.type, TYPED) and not p.is_flag)
    name = max(option.opts, key=len)
    res = _run(script, [*sub, name, "bogus"])
    _one_line(res, " ".join([script, *sub]), f"invalid value for '{name}': 'bogus' ")


@pytest.mark.parametrize("script, sub", [c for c in COMMANDS if any(p.required for p in _command(*c).params)],
                         ids=[i for c, i in zip(COMMANDS, IDS) if any(p.required for p in _command(*c).params)])
def test_missing_argument_or_option(script: str, sub: list[str]) -> None:
    required = [p for p in _command(script, sub).params if p.required]
    line = _one_line(_run(script, sub), " ".join([script, *sub]), "missing ")
    assert any(f"'{p.opts[0] if isinstance(p, click.Option) else p.human_readable_name}" in line
               for p in required), line


@pytest.mark.parametrize("script", sorted(s for s in SCRIPTS if isinstance(_main(s), click.Group)))
def test_unknown_subcommand_and_an_option_without_its_value(script: str) -> None:
    _one_line(_run(script, ["no-such-command"]), script, "no such command 'no-such-command'")
    sub = sorted(_main(script).commands)[0]
    option = next(p for p in _main(script).commands[sub].params if isinstance(p, click.Option) and not p.is_flag)
    _one_line(_run(script, [sub, option.opts[0]]), f"{script} {sub}", f"option '{option.opts[0]}' requires an argument")


def test_help_is_still_help() -> None:
    for script, sub in COMMANDS:
        res = _run(script, [*sub, "--help"])
        assert res.exit_code == 0 and res.output.startswith("Usage: "), (script, sub, res.output)
