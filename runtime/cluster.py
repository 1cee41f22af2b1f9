"""Running a job on a Ray cluster: ``undemon-infer depth --ray`` and ``undemon-infer odometry --ray``.

Depth: the inputs (``undemon.runtime.sources.Inputs``: image files and videos) become a Ray
dataset of input paths, mapped by a pool of actors (Ray Data's batch inference: streaming
execution, a dead worker's batch retried on a new one). Each actor (``DepthActor``) loads the
model once, with ``threads`` inference threads, and runs batches of inputs through the project's
own pipeline (``undemon.runtime.input_batch``): the same files, byte for byte, as a local run, each
written atomically, one complete set per input. A bad input is a failed row, not a failed job.
The run ends with its manifest, ``OUT/manifest.parquet`` (``undemon.runtime.manifest``); with
``resume`` the inputs an earlier run completed are skipped.

Odometry: each sequence is one task (``run_sequences_on_cluster``), writing what a local run of
that sequence writes into ``OUT/<sequence name>``; ``OUT/manifest.parquet`` (``SequenceManifest``)
is rewritten as each ends, and with ``resume`` the sequences it lists as complete are skipped.

Inputs, outputs and ``--model`` must lie where every node sees them at the same path (a shared
file system); the bundled model is installed with the package on every node. A video is one
input: its frames run on one actor, in order. Ray is imported here only (``pip install
".[cluster]"``); the rest of the runtime never needs it.
"""

from __future__ import annotations

import logging
import math
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from undemon.errors import BadInputError, UndemonError, first_line
from undemon.runtime.manifest import COLUMNS, MANIFEST_NAME, completed_outputs, completed_rows, write_manifest
from undemon.runtime.sources import InputItem
from undemon.wording import counted, install_hint

__all__ = ["ClusterError", "Cluster", "import_ray", "connect", "disconnect", "pool_size", "batch_size", "DepthTask",
           "DepthActor", "ClusterDepthSummary", "run_depth_on_cluster", "SequenceOutcome", "SequenceManifest",
           "run_sequences_on_cluster", "HeadWatch"]

#: the largest batch of inputs one actor call takes (each call fills and drains the pipeline once;
#: a dead actor's batch is redone)
MAX_BATCH = 64
#: actor calls per actor that a run aims at (fewer when the inputs are few)
CALLS_PER_ACTOR = 16
#: seconds between checks that the head still answers, and failed checks before it counts as gone
HEAD_CHECK_S, HEAD_CHECKS = 1.0, 3


class ClusterError(UndemonError):
    """The Ray cluster cannot be reached, or was lost; exit code 1."""


def import_ray() -> ModuleType:
    """The ``ray`` module with Ray Data; BadInputError (one line) naming the extra when it is missing."""
    try:
        import ray
        import ray.data  # Ray without its data extra lacks pyarrow and pandas
    except ImportError:
        raise BadInputError(f"--ray needs Ray Data, which the runtime install leaves out: "
                            f"{install_hint('cluster')}") from None
    return ray


@dataclass(frozen=True)
class Cluster:
    """The cluster this process is connected to: its head's address (``host:port``), its CPUs and
    nodes, and whether this process started it (a local one)."""

    address: str
    cpus: int
    nodes: int
    started_here: bool

    def describe(self) -> str:
        """``the Ray cluster at ADDRESS (2 nodes, 8 CPUs)`` or ``a local Ray cluster (8 CPUs)``."""
        where = "a local Ray cluster started here" if self.started_here else f"the Ray cluster at {self.address}"
        nodes = f"{counted(self.nodes, 'node')}, " if not self.started_here else ""
        return f"{where} ({nodes}{counted(self.cpus, 'CPU')})"


def connect(address: str = "auto") -> Cluster:
    """Connect to the cluster at ``address`` ("auto": ``RAY_ADDRESS`` or the cluster ``ray start``
    left on this machine, else a new local one; "HOST:PORT"; "ray://HOST:PORT" through Ray
    Client). ClusterError (one line) when it cannot be reached."""
    ray = import_ray()
    options: dict[str, Any] = {"log_to_driver": False, "logging_level": logging.WARNING}
    started = False
    handlers = _signal_handlers()
    try:
        try:
            ray.init(address=address, **options)
        except ConnectionError:
            if address != "auto":
                raise
            ray.init(**options)
            started = True
    except (ConnectionError, RuntimeError, ValueError, TimeoutError) as exc:
        raise ClusterError(f"cannot reach the Ray cluster at {address}: {first_line(exc)}") from None
    finally:
        for signum, handler in handlers.items():  # Ray's SIGTERM handler exits at once: the caller's stop cleanly
            if handler is not None:
                signal.signal(signum, handler)
    _quiet_ray_data()
    nodes = [n for n in ray.nodes() if n.get("Alive")]
    gcs = ray.get_runtime_context().gcs_address
    return Cluster(gcs, int(ray.cluster_resources().get("CPU", 0)), len(nodes), started)


def _signal_handlers() -> dict[int, Any]:
    """The SIGINT and SIGTERM handlers now (none off the main thread, where they cannot be set)."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}


def disconnect() -> None:
    """Leave the cluster (a local one started by ``connect`` stops); nothing when not connected."""
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        ray.shutdown()


def _quiet_ray_data() -> None:
    """No progress bars or execution banners from Ray Data: the command prints its own progress."""
    from ray.data import DataContext

    context = DataContext.get_current()
    context.enable_progress_bars = False
    context.print_on_execution_start = False
    for name in ("ray", "ray.data"):
        logging.getLogger(name).setLevel(logging.ERROR)


def pool_size(cpus: int, threads: int, actors: int | None = None) -> int:
    """Actors of ``threads`` threads each: ``actors`` when given (BadInputError when the cluster's
    ``cpus`` cannot hold them), else ``cpus // threads``, at least 1."""
    if actors is None:
        return max(1, cpus // threads)
    if actors * threads > max(cpus, 1):
        raise BadInputError(f"--ray-actors {actors} with --threads {threads} needs {actors * threads} CPUs; the "
                            f"cluster has {cpus}")
    return actors


def batch_size(inputs: int, actors: int) -> int:
    """Inputs per actor call: about ``CALLS_PER_ACTOR`` calls per actor, at most ``MAX_BATCH``.

    Each actor holds up to two calls at a time (Ray Data's default), so at the end of a run one
    actor may still have two batches to go while the others idle: small batches keep that tail
    short (a call costs about 6 ms on top of its images)."""
    return max(1, min(MAX_BATCH, math.ceil(inputs / (CALLS_PER_ACTOR * max(actors, 1)))))


@dataclass(frozen=True)
class DepthTask:
    """What every actor of a depth run needs: the output folder, the ``--save`` kinds, the model
    and how to run it (``threads`` inference threads per actor), the camera flags (pixels)."""

    out_dir: str
    save: tuple[str, ...]
    model: str | None = None
    threads: int = 1
    backend: str = "auto"
    precision: str = "auto"
    mirror_average: bool = False
    camera: tuple[float | None, float | None, float | None, float | None] = (None, None, None, None)
    ply_stride: int = 1


class DepthActor:
    """One actor of the pool: the model loaded once, then one batch of inputs per call.

    A call takes a table of ``index``, ``input``, ``video`` and returns one row per input: the
    manifest's columns (``undemon.runtime.manifest``) and ``index``, ``invalid_pixels``,
    ``exit_code`` (0, or the exit code of a problem that is not the input's: the run stops), and on
    the batch's first row ``model_ms`` (the batch's network time), ``log`` (its lines) and
    ``describe`` (the backend line).
    """

    def __init__(self, task: DepthTask) -> None:
        from undemon.runtime.bundle import ModelBundle
        from undemon.runtime.depth import DepthEstimator

        self.task, self.problem = task, None
        self.backend = self.precision = self.describe = None
        try:
            bundle = ModelBundle.load(task.model, need=("disp",), threads=task.threads, backend=task.backend,
                                      precision=task.precision)
            self.estimator = DepthEstimator(bundle, mirror_average=task.mirror_average)
            self.backend, self.precision, self.describe = bundle.disp.backend, bundle.disp.precision, bundle.describe()
        except UndemonError as exc:  # reported on every row: the driver stops with it
            self.problem = exc

    def __call__(self, batch: Any) -> Any:
        import pyarrow as pa

        rows = batch.to_pylist()
        try:
            if self.problem is not None:
                raise self.problem
            out = self._run(rows)
        except UndemonError as exc:
            out = [{"index": r["index"], "input": r["input"], "status": "failed", "error": str(exc),
                    "exit_code": exc.exit_code} for r in rows]
        return pa.Table.from_pylist([{k: row.get(k) for k in _ROW_TYPES} for row in out], schema=_row_schema())

    def _run(self, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
        from undemon.runtime.input_batch import run_input_batch
        from undemon.runtime.intrinsics import CameraFlags

        task = self.task
        items = [InputItem(Path(r["input"]), bool(r["video"])) for r in rows]
        flags = CameraFlags(*task.camera) if any(v is not None for v in task.camera) else None
        result = run_input_batch(items, Path(task.out_dir), self.estimator, flags=flags, save=task.save,
                                 ply_stride=task.ply_stride, workers=1 if task.threads <= 2 else None)
        out = [{**asdict(outcome), "index": r["index"], "backend": self.backend, "precision": self.precision,
                "exit_code": 0} for r, outcome in zip(rows, result.outcomes)]
        if out:
            out[0].update(model_ms=1000.0 * result.model_seconds, log=result.log, describe=self.describe)
        return out


#: the columns of an actor's rows and their Arrow types (``DepthActor``)
_ROW_TYPES = {"index": "int64", "input": "string", "outputs": "strings", "status": "string", "error": "string",
              "milliseconds": "float64", "frames": "int64", "invalid_pixels": "int64", "backend": "string",
              "precision": "string", "exit_code": "int64", "model_ms": "float64", "log": "strings",
              "describe": "string"}


#: what the driver keeps of each row (about 0.7 kB per input)
_KEPT = (*COLUMNS, "index", "invalid_pixels")


def _row_schema() -> Any:
    import pyarrow as pa

    types = {"int64": pa.int64(), "string": pa.string(), "float64": pa.float64(), "strings": pa.list_(pa.string())}
    return pa.schema([(name, types[kind]) for name, kind in _ROW_TYPES.items()])


@dataclass
class ClusterDepthSummary:
    """Totals of a depth run on a cluster: every input's row (manifest order), the wall time
    (seconds) and the actors' network time (seconds)."""

    rows: list[dict[str, Any]]
    manifest: Path
    actors: int = 0
    seconds: float = 0.0
    model_seconds: float = 0.0

    def count(self, status: str) -> int:
        """Inputs of ``status`` ("done", "failed", "skipped")."""
        return sum(1 for r in self.rows if r["status"] == status)

    @property
    def images(self) -> int:
        """Frames written in this run (images, and the frames of videos)."""
        return sum(int(r.get("frames") or 0) for r in self.rows if r["status"] != "skipped")

    @property
    def invalid_pixels(self) -> int:
        """Pixels without a depth in this run's outputs."""
        return sum(int(r.get("invalid_pixels") or 0) for r in self.rows)

    @property
    def images_with_invalid(self) -> int:
        """Inputs with invalid pixels in this run's outputs."""
        return sum(1 for r in self.rows if r.get("invalid_pixels"))

    @property
    def mean_ms(self) -> float:
        """Wall time of the run per image written (ms)."""
        return 1000.0 * self.seconds / max(self.images, 1)

    @property
    def mean_model_ms(self) -> float:
        """Network time per image written (ms), summed over the actors."""
        return 1000.0 * self.model_seconds / max(self.images, 1)

    def first_error(self) -> str | None:
        """The first failed input's problem."""
        return next((r["error"] for r in self.rows if r["status"] == "failed"), None)


def _plan(items: Sequence[InputItem], task: DepthTask, resume: bool) -> tuple[list[dict], list[dict]]:
    """(the inputs to run, as dataset rows; the skipped rows of inputs an earlier run completed)."""
    pending, skipped = [], []
    out = Path(task.out_dir)
    for index, item in enumerate(items):
        done = completed_outputs(item, out, task.save) if resume else None
        if done is None:
            pending.append({"index": index, "input": str(item.path), "video": item.is_video})
        else:
            skipped.append({"index": index, "input": str(item.path), "outputs": done, "status": "skipped",
                            "milliseconds": 0.0, "frames": len(done) // max(len(task.save), 1)})
    return pending, skipped


def run_depth_on_cluster(cluster: Cluster, items: Sequence[InputItem], task: DepthTask, *, actors: int | None = None,
                         resume: bool = False, log: Callable[[str], None] = lambda _m: None,
                         wrap: Callable[[Iterable, int], Iterable] | None = None,
                         on_lost: Callable[[str], None] | None = None) -> ClusterDepthSummary:
    """Depth of every input of ``items`` on ``cluster`` (see the module docstring); the manifest is
    written when every input has its row.

    ``log`` gets the backend line and the camera lines once each, and the invalid-pixel lines;
    ``wrap(rows, total)`` may wrap the rows as they come (a progress bar); ``on_lost(message)`` is
    called when the head stops answering (``HeadWatch``). Raises the first problem that is not an
    input's (a model that cannot be loaded, an output that cannot be written) as it was raised.
    """
    pending, rows = _plan(items, task, resume)
    summary = ClusterDepthSummary(rows, Path(task.out_dir) / MANIFEST_NAME)
    if resume and rows:
        log(f"resume: {counted(len(rows), 'input')} complete from an earlier run, {len(pending)} to do")
    start = time.perf_counter()
    if pending:
        summary.actors = pool_size(cluster.cpus, task.threads, actors)
        with HeadWatch(cluster, on_lost):
            for row in _rows(pending, task, summary.actors, log, wrap):
                summary.model_seconds += float(row.get("model_ms") or 0.0) / 1000.0
                rows.append({k: row[k] for k in _KEPT})  # the driver holds a row per input: only what it needs
    summary.seconds = time.perf_counter() - start
    _remove_dead_writers_files(Path(task.out_dir))
    rows.sort(key=lambda r: r["index"])
    write_manifest(summary.manifest, rows, "depth")
    return summary


def _remove_dead_writers_files(out: Path) -> None:
    """The temporary files a worker killed while writing left in ``out`` and its records folder
    (every actor has finished: no writer is left)."""
    from undemon.atomic import remove_temp_files
    from undemon.formats.prediction_source import SOURCES_DIR

    remove_temp_files(out)
    if (out / SOURCES_DIR).is_dir():
        remove_temp_files(out / SOURCES_DIR)


def _rows(pending: list[dict], task: DepthTask, actors: int, log: Callable[[str], None],
          wrap: Callable[[Iterable, int], Iterable] | None) -> Iterator[dict[str, Any]]:
    """The rows of ``pending`` as the actors finish them; the first problem that is not an input's raised."""
    ray = import_ray()
    from ray.data import ActorPoolStrategy

    seen: set[str] = set()
    dataset = ray.data.from_items(pending, override_num_blocks=min(len(pending), 4 * actors)).map_batches(
        DepthActor, fn_constructor_kwargs={"task": task}, batch_size=batch_size(len(pending), actors),
        compute=ActorPoolStrategy(size=actors), num_cpus=task.threads, batch_format="pyarrow")
    stream = _worker_failures(dataset.iter_rows())
    for row in (stream if wrap is None else wrap(stream, len(pending))):
        if row.get("exit_code"):
            raise _undemon_error(row["error"], int(row["exit_code"]))
        for line in ([row["describe"]] if row.get("describe") else []) + list(row.get("log") or []):
            if line not in seen:
                seen.add(line)
                log(line)
        yield row


def _worker_failures(rows: Iterable[dict[str, Any]]) -> Iterator[dict[str, Any]]:
    """``rows``, with an error a worker raised (a bug, not an input's problem) as one ClusterError."""
    from ray.exceptions import RayError

    try:
        yield from rows
    except RayError as exc:
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
        raise ClusterError(f"a worker failed: {first_line(lines[-1] if lines else exc)}") from None


def _undemon_error(message: str, exit_code: int) -> UndemonError:
    """An UndemonError with ``message`` and ``exit_code`` (the class is not needed past its code)."""
    error = UndemonError(message)
    error.exit_code = exit_code
    return error


@dataclass
class SequenceOutcome:
    """What became of one sequence: its output folder, ``done``, ``failed`` (``error``: the one-line
    problem and ``exit_code``) or ``skipped`` (complete from an earlier run), the lines its run
    printed (``stdout``: the summary line) and logged (``log``), its wall time (ms) and frames."""

    sequence: str
    out_dir: str
    status: str = "done"
    error: str | None = None
    exit_code: int = 0
    stdout: list[str] = field(default_factory=list)
    log: list[str] = field(default_factory=list)
    milliseconds: float = 0.0
    frames: int = 0


def _run_sequence(run_one: Callable[[Path, Path], None], seq: str, out_dir: str) -> SequenceOutcome:
    """On a worker: ``run_one(seq, out_dir)`` with what it prints captured."""
    import contextlib
    import io

    from undemon.runtime.odometry_job import KITTI_NAME

    stdout, stderr = io.StringIO(), io.StringIO()
    outcome = SequenceOutcome(seq, out_dir)
    start = time.perf_counter()
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            run_one(Path(seq), Path(out_dir))
    except UndemonError as exc:
        outcome.status, outcome.error, outcome.exit_code = "failed", str(exc), exc.exit_code
    except Exception as exc:  # noqa: BLE001 - one sequence's bug must not lose the other sequences' outcomes
        outcome.status, outcome.error, outcome.exit_code = "failed", f"internal error ({type(exc).__name__}: {exc})", 1
    outcome.milliseconds = 1000.0 * (time.perf_counter() - start)
    poses = Path(out_dir) / KITTI_NAME
    if outcome.status == "done" and poses.is_file():
        outcome.frames = len(poses.read_text(encoding="utf-8").splitlines())
    outcome.stdout, outcome.log = stdout.getvalue().splitlines(), stderr.getvalue().splitlines()
    return outcome


class SequenceManifest:
    """``OUT/manifest.parquet`` of a sequences run: one row per sequence, rewritten (atomically) as
    each sequence ends, so that a run cut short still says which sequences it completed."""

    def __init__(self, out: Path, sequences: Sequence[tuple[Path, Path]]) -> None:
        self.path, self.out = out / MANIFEST_NAME, out
        self.order = {str(seq): i for i, (seq, _) in enumerate(sequences)}
        self.rows: dict[str, dict[str, Any]] = {}

    def earlier(self) -> dict[str, dict[str, Any]]:
        """The earlier run's complete sequences (``completed_rows``), by resolved path."""
        return completed_rows(self.path)

    def add(self, outcome: SequenceOutcome, outputs: list[str] | None = None) -> None:
        """``outcome``'s row (its files listed now, or ``outputs``); the manifest rewritten."""
        if outputs is None:
            folder = Path(outcome.out_dir)
            outputs = sorted(str(f.relative_to(self.out)) for f in folder.rglob("*") if f.is_file()) \
                if outcome.status == "done" else []
        self.rows[outcome.sequence] = {"input": outcome.sequence, "outputs": outputs, "status": outcome.status,
                                       "error": outcome.error, "milliseconds": outcome.milliseconds,
                                       "frames": outcome.frames}
        write_manifest(self.path, sorted(self.rows.values(), key=lambda r: self.order[r["input"]]), "odometry")


def run_sequences_on_cluster(cluster: Cluster, sequences: Sequence[tuple[Path, Path]],
                             run_one: Callable[[Path, Path], None], *, threads: int = 1,
                             manifest: SequenceManifest | None = None, resume: bool = False,
                             on_done: Callable[[SequenceOutcome], None] = lambda _o: None,
                             on_lost: Callable[[str], None] | None = None) -> list[SequenceOutcome]:
    """Run ``run_one(seq, out_dir)`` for every (sequence, output folder) of ``sequences`` as one Ray
    task each (``threads`` CPUs; a task whose worker died is run again), in parallel as the
    cluster's CPUs allow; ``on_done`` gets each outcome as it comes, and ``manifest`` its row.
    ``resume``: the sequences the manifest's earlier run completed are skipped. ``run_one`` must be
    picklable (a module-level function, or a ``functools.partial`` of one); its UndemonError fails
    its sequence only."""
    ray = import_ray()
    earlier = manifest.earlier() if manifest is not None and resume else {}
    outcomes: list[SequenceOutcome | None] = [None] * len(sequences)
    pending = []
    for i, (seq, out) in enumerate(sequences):
        row = earlier.get(str(seq.resolve()))
        if row is None or manifest is None:
            pending.append((i, seq, out))
            continue
        outcomes[i] = SequenceOutcome(str(seq), str(out), "skipped", frames=int(row.get("frames") or 0))
        manifest.add(outcomes[i], list(row["outputs"]))
    task = ray.remote(num_cpus=threads, max_retries=3)(_run_sequence)
    order = {task.remote(run_one, str(seq), str(out)): i for i, seq, out in pending}
    waiting = list(order)
    with HeadWatch(cluster, on_lost, "rerun with --resume to run the sequences it did not finish"):
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1)
            outcome = outcomes[order[ready[0]]] = ray.get(ready[0])
            if manifest is not None:
                manifest.add(outcome)
            on_done(outcome)
    return [o for o in outcomes if o is not None]


class HeadWatch:
    """While open, checks every ``HEAD_CHECK_S`` seconds that the cluster's head accepts connections;
    after ``HEAD_CHECKS`` failed checks in a row calls ``on_lost(message)`` once, the message ending
    in ``advice`` (on the watching thread: it should end the process, which Ray would otherwise
    stop after a minute of retries).
    Nothing is watched for a cluster started here, or without ``on_lost``."""

    def __init__(self, cluster: Cluster, on_lost: Callable[[str], None] | None,
                 advice: str = "rerun with --resume to finish") -> None:
        self.cluster, self.on_lost, self.advice = cluster, on_lost, advice
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._watch, name="undemon-head-watch", daemon=True)

    def __enter__(self) -> HeadWatch:
        if self.on_lost is not None and not self.cluster.started_here:
            self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()

    def _watch(self) -> None:
        host, _, port = self.cluster.address.rpartition(":")
        failures = 0
        while not self.stop.wait(HEAD_CHECK_S):
            try:
                socket.create_connection((host, int(port)), timeout=5.0).close()
                failures = 0
            except OSError as exc:
                failures += 1
                if failures >= HEAD_CHECKS and not self.stop.is_set():
                    assert self.on_lost is not None
                    self.on_lost(f"lost the Ray cluster at {self.cluster.address}: its head does not answer "
                                 f"({exc.strerror or type(exc).__name__}); {self.advice}")
                    return
