"""Shared helpers of the command-line tools: one-line errors with exit codes, progress, messages.

``run_cli`` turns ``undemon.errors.UndemonError`` into ``error: <message>`` on stderr (one line)
and the error's ``exit_code``, so users never see a traceback for a bad input or an interrupted
run. Other cases: OSError exit 1; MemoryError exit 1; a missing module of the train extra (torch,
onnx, onnxscript: ``undemon-train`` / ``undemon-export`` without ``pip install ".[train]"``)
names the extra to install, exit 2; a missing runtime dependency (cv2, numpy, onnxruntime: an
install without its dependencies) names the package, exit 2; any other exception ``error: internal error
...`` exit 1 (``UNDEMON_TRACEBACK=1`` shows the traceback instead). SIGINT (Ctrl-C) and SIGTERM
both raise ``KeyboardInterrupt`` in the command, so that it stops the same clean way (``with``
blocks and ``undemon.atomic`` remove partial files; odometry keeps the poses so far); the command
then prints ``interrupted (SIGINT)`` / ``interrupted (SIGTERM)`` and exits 130 / 143 (128 + signal;
a KeyboardInterrupt without a signal: ``interrupted``, 130).

Every command is a ``Command`` (a ``Group`` with subcommands): click's own usage errors (a missing
argument, a bad option value, an unknown option or subcommand) are one line too, ``error: MESSAGE
(see COMMAND --help)``, exit code 2, instead of click's usage block.

Example::

    @click.command(cls=Command)
    @click.argument("path")
    @run_cli
    def main(path: str) -> None:
        ...
"""

from __future__ import annotations

import contextlib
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
from undemon.wording import install_hint

__all__ = ["run_cli", "version_option", "progress", "progress_wrapper", "log", "fail", "check_output_files",
           "Command", "Group", "OneLineUsageError"]

# Native libraries print their own diagnostics on stderr (FFmpeg: "moov atom not found", OpenCV:
# "[ WARN:0@...]") for problems that the commands report themselves in one line. Quiet by default
# (read when OpenCV first uses them); set these variables in the environment to see them.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # AV_LOG_QUIET
os.environ.setdefault("OPENCV_LOG_LEVEL", "SILENT")

#: the modules of the ``train`` extra (``pip install ".[train]"``): training and export need them
TRAIN_EXTRA_MODULES = ("torch", "onnx", "onnxscript")
#: the modules every install needs (the runtime's own dependencies), with the distribution of each
RUNTIME_MODULES = {"cv2": "opencv-python-headless", "numpy": "numpy", "onnxruntime": "onnxruntime"}

T = TypeVar("T")
F = TypeVar("F", bound=Callable[..., Any])


def version_option(func: F) -> F:
    """``--version``: print ``<command> <undemon version>`` and exit 0 (on every undemon-* command)."""
    from undemon import __version__

    return click.version_option(__version__, "--version", message="%(prog)s %(version)s",
                                help="Show the undemon version and exit.")(func)


class OneLineUsageError(click.UsageError):
    """A usage error (missing argument, bad option value, unknown option or command) shown as one
    line, ``error: MESSAGE (see COMMAND --help)``, exit code 2, instead of click's usage block."""

    def __init__(self, message: str, ctx: click.Context | None, command_path: str) -> None:
        super().__init__(message, ctx)
        self.command_path = ctx.command_path if ctx is not None else command_path

    def show(self, file: Any = None) -> None:
        text = " ".join(self.format_message().split()).rstrip(".")
        text = text[:1].lower() + text[1:] if text[1:2].islower() else text
        click.echo(f"error: {text} (see {self.command_path} --help)", err=True)


@contextlib.contextmanager
def _one_line_usage(command_path: str) -> Iterator[None]:
    """Re-raise click's usage errors as ``OneLineUsageError`` (a request for help is left alone)."""
    try:
        yield
    except (OneLineUsageError, click.exceptions.NoArgsIsHelpError):
        raise
    except click.UsageError as exc:
        raise OneLineUsageError(exc.format_message(), exc.ctx, command_path) from exc


def _path(info_name: str | None, parent: click.Context | None) -> str:
    """The command path of a context about to be made (``undemon-infer odometry``)."""
    return " ".join(n for n in (parent.command_path if parent is not None else "", info_name or "") if n)


class Command(click.Command):
    """The click command class of every undemon command: usage errors in one line (``OneLineUsageError``)."""

    def make_context(self, info_name: str | None, args: list[str], parent: click.Context | None = None,
                     **extra: Any) -> click.Context:
        with _one_line_usage(_path(info_name, parent)):
            return super().make_context(info_name, args, parent, **extra)


class Group(click.Group):
    """The click group class of the undemon commands with subcommands (``Command`` for each)."""

    command_class = Command

    def make_context(self, info_name: str | None, args: list[str], parent: click.Context | None = None,
                     **extra: Any) -> click.Context:
        with _one_line_usage(_path(info_name, parent)):
            return super().make_context(info_name, args, parent, **extra)

    def invoke(self, ctx: click.Context) -> Any:
        with _one_line_usage(ctx.command_path):  # an unknown subcommand
            return super().invoke(ctx)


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
        except ImportError as exc:
            missing = (exc.name or "").split(".")[0]
            if missing in RUNTIME_MODULES:
                fail(f"{missing} cannot be imported, and every undemon install needs it: pip install "
                     f"{RUNTIME_MODULES[missing]} (or install undemon again with its dependencies)", 2)
            if missing not in TRAIN_EXTRA_MODULES:
                if os.environ.get("UNDEMON_TRACEBACK"):
                    raise
                _internal_error(exc)
            fail(f"{_command_name()} needs {missing}, which the runtime install leaves out: install the train extra "
                 f"with: {install_hint('train')}", 2)
        except (click.exceptions.ClickException, click.exceptions.Abort, click.exceptions.Exit):
            raise
        except Exception as exc:  # a bug: one line unless asked for the traceback
            if os.environ.get("UNDEMON_TRACEBACK"):
                raise
            _internal_error(exc)

    return wrapper  # type: ignore[return-value]


def _internal_error(exc: BaseException) -> None:
    fail(f"internal error ({type(exc).__name__}: {exc}); rerun with UNDEMON_TRACEBACK=1 for the "
         f"traceback and please report it", 1)


def _command_name() -> str:
    ctx = click.get_current_context(silent=True)
    return ctx.command_path if ctx is not None else "this command"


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


#: the progress bars being drawn on a terminal now (``log`` ends their line before a message)
_BARS: list[Any] = []
#: without a terminal, a progress line every this fraction of the total
PLAIN_PROGRESS_STEP = 0.1


def _stderr_is_terminal() -> bool:
    stream = sys.stderr
    return bool(getattr(stream, "isatty", None)) and stream.isatty()


def progress(iterable: Iterable[T], total: int | None = None, label: str = "") -> Iterator[T]:
    """Yield from ``iterable`` while showing progress on stderr.

    On a terminal: a bar (``label [####----] 12/150 00:00:04``). Otherwise (a log file, a
    pipe): plain lines ``label: 15/150`` at every tenth of ``total`` and at the end (every 100
    items when the total is unknown), never a bare label. Print messages during the loop with
    ``log`` so that they start on their own line.
    """
    if not _stderr_is_terminal():
        yield from _plain_progress(iterable, total, label)
        return
    with click.progressbar(iterable, length=total, label=label, file=sys.stderr, show_pos=True,
                           show_eta=True) as bar:
        _BARS.append(bar)
        try:
            yield from bar
        finally:
            _BARS.remove(bar)


def _plain_progress(iterable: Iterable[T], total: int | None, label: str) -> Iterator[T]:
    name = label or "progress"
    step = max(1, round(total * PLAIN_PROGRESS_STEP)) if total else 100
    count = 0
    for item in iterable:
        yield item
        count += 1
        if count % step == 0 and count != total:
            click.echo(f"{name}: {count}/{total}" if total else f"{name}: {count}", err=True)
    click.echo(f"{name}: {count}/{total} done" if total else f"{name}: {count} done", err=True)


def log(message: str) -> None:
    """Print ``message`` on stderr on a line of its own, also while a progress bar is drawn
    (the bar's line is cleared first; the bar redraws itself below on its next step)."""
    if _BARS and _stderr_is_terminal():
        sys.stderr.write("\r\x1b[2K")
    click.echo(message, err=True)


def progress_wrapper(label: str) -> Callable[[Iterable[T], int], Iterable[T]]:
    """``wrap(iterable, total)`` for the runtime's jobs: ``progress`` for runs of more than one item."""
    return lambda iterable, total: progress(iterable, total=total, label=label) if total > 1 else iterable


_MIRROR_HELP = {
    "depth": "Also run the network on the left-right mirrored image and blend the two disparities "
             "(monodepth's post-processing; twice the network time).",
    "odometry": "Also run the networks on the left-right mirrored frames and average: the pose of each "
                "window with its mirrored window's (mirrored about the training camera's principal "
                "point), the depth (of the geometric steps, --depth and --map) as undemon-infer depth "
                "--mirror-average (twice the network time).",
    "pose": "Also run the pose network on the left-right mirrored windows and average (as undemon-infer "
            "odometry --mirror-average; twice the network time).",
    "serve": "Also run the networks on the left-right mirrored inputs and average, for every request (as "
             "undemon-infer depth and odometry --mirror-average; twice the network time).",
}


def model_option(use: str = "") -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """``--model``: a model folder from undemon-export (None: the bundled model); ``use`` says what
    the command runs it for ("to run when --pred is not given", ...)."""
    return click.option("--model", type=click.Path(path_type=Path), default=None,
                        help=f"Model folder from undemon-export{' ' + use if use else ''} [the bundled model].")


def threads_option(default: str = "all cores", what: str = "Inference threads") -> Callable[[Callable[..., Any]],
                                                                                          Callable[..., Any]]:
    """``--threads``: the runtime's inference threads (at least 1; None: ``default``)."""
    return click.option("--threads", type=click.IntRange(min=1), default=None, help=f"{what} [{default}].")


def mirror_option(kind: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """--mirror-average for a depth, odometry or pose command."""
    return click.option("--mirror-average", "mirror_average", is_flag=True, default=False, help=_MIRROR_HELP[kind])


def centre_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """--centre-principal-point."""
    return click.option("--centre-principal-point", "centre_principal_point", is_flag=True, default=False,
                        help="Shift the pose network's frames so that the training camera's principal point "
                             "lies on the image centre: a network trained with the "
                             "paper's flip about the image centre saw the principal point at two places, and "
                             "can read that as a slight turn (no extra network time). A network trained with "
                             "the flip about the principal point is left as it is.")(func)


def note_if_not_centred(asked: bool, source: Any) -> None:  # source: undemon.runtime.motion.PoseNetSource
    """One note line on stderr where --centre-principal-point was given for a pose network that it
    leaves as it is (one trained with the flip about the principal point)."""
    if asked and not source.centre_principal_point:
        log("note: the pose network was trained with the flip about the principal point: "
            "--centre-principal-point leaves its frames as they are")


def both_directions_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """--both-directions."""
    return click.option("--both-directions", "both_directions", is_flag=True, default=False,
                        help="Take each step as the mean of its two estimates: forward from the window centred "
                             "on its first frame, backward from the next window (no extra network time; each "
                             "pose is known one frame later).")(func)
