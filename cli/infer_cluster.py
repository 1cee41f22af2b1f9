"""``undemon-infer depth --ray`` and ``undemon-infer odometry --ray``: the commands' runs on a Ray
cluster (``undemon.runtime.cluster``), their options and their summary lines."""

from __future__ import annotations

import contextlib
import functools
import importlib
import os
import re
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import click

from undemon.cli.common import log, progress_wrapper
from undemon.errors import BadInputError
from undemon.wording import counted

__all__ = ["ray_option", "depth_cluster_options", "check_local_flags", "depth_on_cluster", "odometry_on_cluster",
           "run_odometry_here", "lost_cluster"]

#: depth options that a cluster run does not take (a ROS 2 bag is read in order, on one machine)
_LOCAL_ONLY = {"mcap": "--mcap", "topic": "--topic", "camera_info_topic": "--camera-info-topic"}


def _check_address(ctx: click.Context, param: click.Parameter, value: str | None) -> str | None:
    """--ray's value: "auto", HOST:PORT or ray://HOST:PORT; a path here is an input that --ray took."""
    if value is None or value == "auto" or value.startswith("ray://"):
        return value
    if ":" not in value or Path(value).exists():
        raise click.BadParameter(f"{value!r} is not auto, HOST:PORT or ray://HOST:PORT (put --ray after the "
                                 "inputs, or give it a value: --ray auto)")
    return value


def ray_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """--ray [auto|ADDRESS]."""
    return click.option("--ray", "ray", default=None, is_flag=False, flag_value="auto", metavar="[auto|ADDRESS]",
                        callback=_check_address,
                        help="Run on a Ray cluster (pip install \".[cluster]\"): ADDRESS (HOST:PORT of its head, "
                             "or ray://HOST:PORT), or auto (alone: RAY_ADDRESS or the cluster ray start left on "
                             "this machine, else a local one started for the run).")(func)


def depth_cluster_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """--ray, --ray-actors, --resume."""
    func = click.option("--resume", is_flag=True, default=False,
                        help="With --ray: skip the inputs whose outputs an earlier run completed (every --save "
                             "file and the record naming the input).")(func)
    func = click.option("--ray-actors", "ray_actors", type=click.IntRange(min=1), default=None, metavar="N",
                        help="With --ray: N actors, each with the model loaded once [the cluster's CPUs // "
                             "--threads].")(func)
    return ray_option(func)


def check_local_flags(**given: Any) -> None:
    """BadInputError for a cluster-only flag given without --ray."""
    names = [f"--{k.replace('_', '-')}" for k, v in given.items() if v not in (None, False)]
    if names:
        raise BadInputError(f"{' and '.join(names)} {'go' if len(names) > 1 else 'goes'} with --ray")


def lost_cluster(message: str) -> None:
    """The head is gone: ``error: message`` and exit 1 at once (Ray's own threads would wait a minute)."""
    click.echo(f"error: {message}", err=True)
    sys.stderr.flush()
    sys.stdout.flush()
    os._exit(1)


@contextlib.contextmanager
def _native_stderr_aside() -> Iterator[None]:
    """While open, what native code writes on file descriptor 2 (Ray's C++ log lines, which the
    session's log files hold as well) is discarded; ``sys.stderr`` (this command's messages and
    progress) still reaches the terminal through a copy of it."""
    sys.stderr.flush()
    saved = os.dup(2)
    python_stderr = sys.stderr
    ours = _writes_to_fd2(python_stderr)
    if ours:
        sys.stderr = os.fdopen(os.dup(saved), "w", buffering=1, encoding="utf-8", errors="backslashreplace")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    os.close(devnull)
    try:
        yield
    finally:
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.close(saved)
        if ours:
            sys.stderr.close()
            sys.stderr = python_stderr


def _writes_to_fd2(stream: Any) -> bool:
    """Whether ``stream`` is the process's file descriptor 2 (not a test runner's capture)."""
    try:
        return stream.fileno() == 2
    except (AttributeError, OSError, ValueError):
        return False


@contextlib.contextmanager
def _connected(address: str) -> Iterator[Any]:
    """The cluster at ``address`` (``undemon.runtime.cluster.connect``), left at the end; Ray's own
    lines off the terminal meanwhile."""
    from undemon.runtime.cluster import connect, disconnect

    with _native_stderr_aside():
        try:
            yield connect(address)
        finally:
            disconnect()


def _depth_task(params: dict[str, Any], out: Path) -> Any:
    """The actors' ``DepthTask`` from the depth command's parameters."""
    from undemon.runtime.cluster import DepthTask
    from undemon.runtime.intrinsics import CameraFlags
    from undemon.runtime.writers import parse_save

    camera = (params["fx"], params["fy"], params["cx"], params["cy"])
    CameraFlags(*camera)  # checked here, where the values enter
    model = params["model"]
    return DepthTask(str(out.resolve()), parse_save(params["save"], params["ply"]),
                     None if model is None else str(Path(model).resolve()), params["threads"] or 1,
                     params["backend"], params["precision"], params["mirror_average"], camera)


def depth_on_cluster(paths: tuple[str, ...], out: Path, address: str, params: dict[str, Any]) -> None:
    """``undemon-infer depth PATHS --out OUT --ray ADDRESS`` (``params``: the command's parameters)."""
    from undemon.runtime.cluster import run_depth_on_cluster
    from undemon.runtime.depth_job import plan_outputs
    from undemon.runtime.manifest import check_manifest_kind
    from undemon.runtime.sources import Inputs
    from undemon.runtime.writers import check_output_dir

    refused = [flag for key, flag in _LOCAL_ONLY.items() if params.get(key) is not None]
    if refused:
        raise BadInputError(f"{', '.join(refused)}: not with --ray (a ROS 2 bag and its MCAP run on one machine)")
    task = _depth_task(params, out)
    items = Inputs(paths).items()
    plan_outputs(items, out, task.save)
    check_output_dir(out)
    check_manifest_kind(out, "depth")
    with _connected(address) as cluster:
        log(f"ray: {cluster.describe()}, {counted(task.threads, 'inference thread')} per actor")
        summary = run_depth_on_cluster(cluster, items, task, actors=params["ray_actors"], resume=params["resume"],
                                       log=log, wrap=progress_wrapper("depth"), on_lost=lost_cluster)
    invalid = (f"; {counted(summary.invalid_pixels, 'invalid pixel')} in "
               f"{counted(summary.images_with_invalid, 'image')}" if summary.invalid_pixels else "; no invalid pixels")
    failed, skipped = summary.count("failed"), summary.count("skipped")
    click.echo(f"depth: {counted(summary.images, 'image')}, mean {summary.mean_ms:.1f} ms per image (network "
               f"{summary.mean_model_ms:.1f} ms){invalid}{f'; {failed} failed (bad input)' if failed else ''}; "
               f"outputs in {out}; {counted(summary.actors, 'actor')}: {summary.count('done')} done, {failed} failed, "
               f"{skipped} skipped (complete before); manifest {summary.manifest}")
    if failed and (not params["skip_bad"] or failed == len(summary.rows)):
        raise BadInputError(f"{failed} of {counted(len(summary.rows), 'input')} failed (first: "
                            f"{summary.first_error()}); {summary.manifest} lists each with its problem")


def _sequence_folders(seq_dirs: tuple[Path, ...], out: Path) -> list[tuple[Path, Path]]:
    """(sequence, OUT/<its name>) for each; BadInputError when two share a name."""
    from undemon.formats.sequence import is_video_file

    named: dict[str, Path] = {}
    for seq in seq_dirs:
        name = seq.stem if is_video_file(seq) else seq.resolve().name
        if name in named:
            raise BadInputError(f"{seq} and {named[name]} would write the same folder {out / name}; rename one or "
                                "run them separately")
        named[name] = seq
    return [(seq, out / name) for name, seq in named.items()]


#: the progress lines of a sequence's run (its log keeps the rest)
_PROGRESS = re.compile(r"^odometry: \d+(/\d+)?( done)?$")


#: the odometry command, found by name on a worker (undemon.cli.infer imports this module)
_ODOMETRY = ("undemon.cli.infer", "main", "odometry")


def run_odometry_here(params: dict[str, Any], seq: Path, out_dir: Path) -> None:
    """On a worker: what ``undemon-infer odometry SEQ --out OUT_DIR`` with the options ``params`` does
    (the command's own function, its errors raised as they are)."""
    module, group, name = _ODOMETRY
    main = getattr(importlib.import_module(module), group)
    command = main.commands[name]
    run = getattr(command.callback, "__wrapped__", command.callback)  # without run_cli: errors are raised
    with click.Context(command, info_name="odometry", parent=click.Context(main, info_name="undemon-infer")):
        run(**{**params, "seq_dirs": (seq,), "out": out_dir, "ray": None, "resume": False})


def odometry_on_cluster(seq_dirs: tuple[Path, ...], out: Path, address: str | None, params: dict[str, Any]) -> None:
    """``undemon-infer odometry SEQ... --out OUT --ray ADDRESS`` (``params``: the command's
    parameters): each sequence as one task into ``OUT/<its name>``, as a local run of it writes;
    ``OUT/manifest.parquet`` lists them, and ``--resume`` skips those an earlier run completed."""
    from undemon.runtime.cluster import SequenceManifest, run_sequences_on_cluster
    from undemon.runtime.manifest import check_manifest_kind
    from undemon.runtime.writers import check_output_dir

    if address is None:
        raise BadInputError(f"{counted(len(seq_dirs), 'sequence')} given: one at a time, or several at once on a "
                            "Ray cluster with --ray")
    options = {k: v for k, v in params.items() if k not in ("seq_dirs", "out", "ray", "resume")}
    if len(seq_dirs) > 1 and (options.get("gt") is not None or options.get("map_path") is not None):
        raise BadInputError("--gt and --map name one sequence's files: run such a sequence on its own")
    sequences = _sequence_folders(seq_dirs, out)
    check_output_dir(out)
    check_manifest_kind(out, "odometry")
    manifest = SequenceManifest(out, sequences)
    threads = options["threads"] = options.get("threads") or 1
    with _connected(address) as cluster:
        log(f"ray: {cluster.describe()}, {counted(len(sequences), 'sequence')}, "
            f"{counted(threads, 'inference thread')} each")
        outcomes = run_sequences_on_cluster(cluster, sequences, functools.partial(run_odometry_here, options),
                                            threads=threads, manifest=manifest, resume=params["resume"],
                                            on_done=_report, on_lost=lost_cluster)
    failed = [o for o in outcomes if o.status == "failed"]
    skipped = sum(o.status == "skipped" for o in outcomes)
    if params["resume"]:
        log(f"resume: {counted(skipped, 'sequence')} complete from an earlier run, {len(outcomes) - skipped} run")
    click.echo(f"odometry: {counted(len(outcomes), 'sequence')}: {len(outcomes) - len(failed) - skipped} done, "
               f"{len(failed)} failed, {skipped} skipped (complete before); outputs in {out}; manifest {manifest.path}")
    if failed:
        raise BadInputError(f"{len(failed)} of {counted(len(outcomes), 'sequence')} failed (first: "
                            f"{failed[0].sequence}: {failed[0].error})")


def _report(outcome: Any) -> None:
    """A sequence's lines as it ends: its log (prefixed with the sequence), its summary line."""
    for line in outcome.log:
        if not _PROGRESS.match(line):
            log(f"{outcome.sequence}: {line}")
    for line in outcome.stdout:
        click.echo(line)
    if outcome.error is not None:
        log(f"{outcome.sequence}: failed: {outcome.error}")
