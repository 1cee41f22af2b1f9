"""The whole benchmark: latency side by side, FLOPs and floors, profiler, end-to-end, memory.

``run_bench(config)`` returns a ``BenchResult``: JSON-ready records (a list; every record has
``model``, ``runtime``, ``height``, ``width``, ``threads``, ``p50_ms``, ``p90_ms``, ``min_ms``,
``runs``, null where a figure does not apply) and the text report that ``undemon-bench`` prints.
"""

from __future__ import annotations

import datetime
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from undemon.bench.flops import count_flops_file
from undemon.bench.machine import LoadMeter, gemm_rate, import_time, machine_info
from undemon.bench.processes import depth_throughput, odometry_throughput
from undemon.bench.profiling import profile_model
from undemon.bench.runners import RUNTIMES, Runner, Skipped, opencv_runner, ort_runner, torch_runner
from undemon.bench.stats import LatencyStats, time_interleaved
from undemon.bench.targets import Target, evaluate_targets
from undemon.errors import BadInputError, ModelError
from undemon.runtime.bundle import INT8_FILES, MODEL_FILES, default_model_dir
from undemon.runtime.metadata import ModelMetadata
from undemon.runtime.session import default_threads

__all__ = ["BenchConfig", "BenchResult", "run_bench", "REQUIRED_KEYS"]

REQUIRED_KEYS = ("model", "runtime", "height", "width", "threads", "p50_ms", "p90_ms", "min_ms", "runs")


@dataclass
class BenchConfig:
    """What to measure (see ``undemon-bench --help``)."""

    model: Path | None = None
    random_init: bool = False
    height: int = 256
    width: int = 512
    runs: int = 20
    warmup: int = 3
    threads: int = field(default_factory=default_threads)
    runtimes: tuple[str, ...] = RUNTIMES
    profile: bool = True
    end_to_end: bool = True
    e2e_images: int = 1000
    e2e_size: tuple[int, int] = (1242, 375)
    odometry_frames: int = 200
    e2e_baseline: bool = True
    gemm_n: int = 4096
    import_repeat: int = 3
    work: Path | None = None


class _Lines(list):
    """A list of report lines that passes every line to ``emit`` as it is added."""

    def __init__(self, emit: Callable[[str], None]) -> None:
        super().__init__()
        self.emit = emit

    def append(self, line: str) -> None:  # type: ignore[override]
        super().append(line)
        self.emit(line)

    def extend(self, lines) -> None:  # type: ignore[override]  # noqa: ANN001
        for line in lines:
            self.append(line)

    def __iadd__(self, lines):  # type: ignore[override]  # noqa: ANN001, ANN204
        self.extend(lines)
        return self


@dataclass
class BenchResult:
    """Records (JSON), report lines (text; each passed to ``emit`` as soon as it is known, so an
    interrupted run keeps what it measured) and the targets' verdicts."""

    records: list[dict[str, object]] = field(default_factory=list)
    emit: Callable[[str], None] = field(default=lambda _line: None, repr=False)
    lines: list[str] = field(init=False)
    targets: list[Target] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.lines = _Lines(self.emit)


def _record(model: str, runtime: str, height: int | None, width: int | None, threads: int,
            stats: LatencyStats | None = None, **extra: object) -> dict[str, object]:
    rec: dict[str, object] = {"model": model, "runtime": runtime, "height": height, "width": width, "threads": threads,
                              "p50_ms": None, "p90_ms": None, "min_ms": None, "runs": None}
    if stats is not None:
        rec.update(stats.as_dict())
    rec.update(extra)
    return rec


def _metadata(path: Path, kind: str | None = None) -> ModelMetadata:
    from undemon.runtime.bundle import OnnxModel

    meta = OnnxModel.open(path, 1).metadata
    if kind is not None and meta.kind != kind:
        raise ModelError(f"{path}: is a {meta.kind} model (kind={meta.kind} in its metadata), not a {kind} model")
    return meta


def _model_dir(config: BenchConfig, work: Path, log: Callable[[str], None]) -> tuple[Path, str]:
    if config.random_init:
        from undemon.bench.prepare import random_init_model, synthetic_frames

        frames = work / f"calib_frames_{config.height}x{config.width}"
        synthetic_frames(frames, 20, config.height, config.width, seed=11)
        return random_init_model(work, config.height, config.width, frames, log), "paper-size network, random weights"
    if config.model is not None:
        if not (config.model / MODEL_FILES["disp"]).is_file():
            raise ModelError(f"{config.model}: no {MODEL_FILES['disp']} (pass an undemon-export folder)")
        return config.model, str(config.model)
    folder = default_model_dir()
    if not (folder / MODEL_FILES["disp"]).is_file():
        raise ModelError(f"{folder}: no bundled default model is installed; pass --model DIR (an undemon-export "
                         f"folder) or --random-init (the paper-size network with random weights)")
    return folder, "the bundled default model"


def _runners(folder: Path, config: BenchConfig, modules: dict[str, object]) -> tuple[list[Runner], list[Skipped]]:
    runners: list[Runner] = []
    skipped: list[Skipped] = []
    for kind in ("disp", "pose"):
        fp32 = folder / MODEL_FILES[kind]
        if not fp32.is_file():
            skipped.append(Skipped(kind, "all", f"no {fp32.name} in {folder}"))
            continue
        meta = _metadata(fp32)
        channels = 3 if kind == "disp" else 3 * meta.snippet
        x = np.random.default_rng(0).random((1, channels, meta.input_height, meta.input_width), dtype=np.float32)
        int8 = folder / INT8_FILES[kind]
        candidates: list[Runner | Skipped] = []
        if "ort-fp32" in config.runtimes:
            candidates.append(ort_runner(kind, fp32, x, config.threads))
        if "ort-int8" in config.runtimes:
            candidates.append(ort_runner(kind, int8, x, config.threads) if int8.is_file()
                              else Skipped(kind, "ort-int8", f"no {int8.name} (undemon-export --int8)"))
        if "torch-eager" in config.runtimes:
            candidates.append(torch_runner(kind, fp32, x, config.threads, modules.get(kind)))
        if "opencv-dnn" in config.runtimes:
            candidates.append(opencv_runner(kind, fp32, x, config.threads))
        for c in candidates:
            (runners if isinstance(c, Runner) else skipped).append(c)
    return runners, skipped


def run_bench(config: BenchConfig, log: Callable[[str], None] = lambda _m: None,
              result: BenchResult | None = None) -> BenchResult:
    """Run every measurement of ``config`` into ``result`` (a new one by default); ``log`` gets
    progress lines. On an exception ``result`` holds everything measured before it."""
    if config.runs < 1 or config.threads < 1:
        raise BadInputError(f"--runs and --threads must be >= 1, got {config.runs}, {config.threads}")
    unknown = [r for r in config.runtimes if r not in RUNTIMES]
    if unknown:
        raise BadInputError(f"unknown runtime(s) {', '.join(unknown)}; choose from {', '.join(RUNTIMES)}")
    result = BenchResult() if result is None else result
    tmp = None
    if config.work is None:
        tmp = tempfile.mkdtemp(prefix="undemon-bench-")
        work = Path(tmp)
    else:
        work = config.work
        work.mkdir(parents=True, exist_ok=True)
    try:
        _run(config, work, result, log)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return result


def _run(config: BenchConfig, work: Path, result: BenchResult, log: Callable[[str], None]) -> None:
    t = config.threads
    out = result.lines
    info = machine_info()
    folder, label = _model_dir(config, work, log)
    for kind, name in MODEL_FILES.items():  # readable and of the right kind, before any measurement
        if (folder / name).is_file():
            _metadata(folder / name, kind)
    out += [f"undemon-bench, {datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}",
            f"machine: {info.describe()}", f"model: {label} ({folder})", f"threads: {t}"]
    result.records.append(_record("machine", "info", None, None, t, cpu=info.cpu, cores=info.cores,
                                  flags=list(info.flags), versions=info.versions))

    # FLOPs, GEMM rates, floors
    flops = {k: sum(l.flops for l in count_flops_file(folder / MODEL_FILES[k])) for k in ("disp", "pose")
             if (folder / MODEL_FILES[k]).is_file()}
    log("measuring the GEMM rates ...")
    rates = {"fp32": gemm_rate(t, "fp32", n=config.gemm_n), "int8": gemm_rate(t, "int8", n=config.gemm_n)}
    for precision, rate in rates.items():
        result.records.append(_record("machine", f"gemm-{precision}", config.gemm_n, config.gemm_n, t,
                                      gflops=rate / 1e9, source="numpy matmul" if precision == "fp32"
                                      else "onnxruntime MatMulInteger u8s8"))
    sizes = {k: (_metadata(folder / MODEL_FILES[k]).input_height, _metadata(folder / MODEL_FILES[k]).input_width)
             for k in flops}
    for kind, f in flops.items():
        h, w = sizes[kind]
        out.append(f"{kind}: {f / 1e9:.2f} GFLOP at {h}x{w} (Conv/Gemm MACs x 2); floor at the measured GEMM rate: "
                   f"fp32 {1000 * f / rates['fp32']:.1f} ms ({rates['fp32'] / 1e9:.0f} GFLOP/s), "
                   f"int8 {1000 * f / rates['int8']:.1f} ms ({rates['int8'] / 1e9:.0f} GOP/s)")
        result.records.append(_record(kind, "flops", h, w, t, gflop=f / 1e9,
                                      floor_fp32_ms=1000 * f / rates["fp32"], floor_int8_ms=1000 * f / rates["int8"]))

    # latency, all (network, runtime) pairs interleaved
    modules: dict[str, object] = {}
    runners, skipped = _runners(folder, config, modules)
    log(f"timing {len(runners)} network/runtime pairs: {config.warmup} warm-up + {config.runs} interleaved runs ...")
    meter = LoadMeter().start()
    stats = time_interleaved({f"{r.model}/{r.runtime}": r.fn for r in runners}, config.runs, config.warmup)
    others = meter.cores()
    out.append("")
    out.append(f"latency (other processes kept {others:.2f} of {info.cores} cores busy meanwhile; "
               f"p50 and p90 grow with that load, min less so):")
    result.records.append(_record("machine", "load-during-latency", None, None, t, other_cores=others))
    out.append(f"{'model':6s} {'runtime':12s} {'p50 ms':>8s} {'p90 ms':>8s} {'min ms':>8s} {'runs':>5s}  vs ort-int8")
    best = {r.model: stats[f"{r.model}/{r.runtime}"].p50_ms for r in runners if r.runtime == "ort-int8"}
    for r in runners:
        s = stats[f"{r.model}/{r.runtime}"]
        h, w = sizes[r.model]
        ratio = f"{s.p50_ms / best[r.model]:5.2f}x" if r.model in best else ""
        out.append(f"{r.model:6s} {r.runtime:12s} {s.p50_ms:8.1f} {s.p90_ms:8.1f} {s.min_ms:8.1f} {s.runs:5d}  {ratio}")
        result.records.append(_record(r.model, r.runtime, h, w, t, s, file=r.file, precision=r.precision,
                                      gflop=flops.get(r.model, 0) / 1e9, note=r.note))
    for s in skipped:
        out.append(f"{s.model:6s} {s.runtime:12s} skipped: {s.reason}")
        result.records.append(_record(s.model, s.runtime, None, None, t, skipped=s.reason))

    if config.profile:
        out.append("")
        for kind in ("disp",):
            for name in (INT8_FILES[kind], MODEL_FILES[kind]):
                if (folder / name).is_file():
                    log(f"profiling {name} ...")
                    summary = profile_model(folder / name, t, runs=min(config.runs, 10))
                    out += summary.lines()
                    result.records.append(_record(kind, f"profile-{name}", *sizes[kind], t, profile=summary.as_dict()))

    out.append("")
    seconds = import_time(repeat=config.import_repeat)
    out.append(f"import undemon.runtime: {seconds:.3f} s (fresh interpreter, best of {config.import_repeat})")
    result.records.append(_record("runtime", "import", None, None, t, seconds=seconds))
    e2e: dict[str, float] = {}
    if config.end_to_end:
        e2e = _end_to_end(config, folder, work, sizes, stats, runners, result, log)
    result.targets = evaluate_targets(stats, runners, e2e, seconds)
    out.append("")
    out.append("targets (issue 6):")
    out += [f"  {t_.line()}" for t_ in result.targets]


def _end_to_end(config: BenchConfig, folder: Path, work: Path, sizes: dict[str, tuple[int, int]],
                stats: dict[str, LatencyStats], runners: Sequence[Runner], result: BenchResult,
                log: Callable[[str], None]) -> dict[str, float]:
    from undemon.bench.prepare import synthetic_frames

    w, h = config.e2e_size
    t = config.threads
    sources = synthetic_frames(work / f"frames_{w}x{h}", 4 if config.e2e_baseline else 2, h, w, seed=5)
    few = (4, 3) if config.e2e_baseline else (0, 0)
    e2e: dict[str, float] = {}
    log(f"end-to-end: undemon-infer depth on {config.e2e_images} {w}x{h} PNGs ...")
    meter = LoadMeter().start()
    depth = depth_throughput(folder, sources, work, config.e2e_images, t, few=few[0])
    others = meter.cores()
    used = "ort-int8" if (folder / INT8_FILES["disp"]).is_file() else "ort-fp32"
    own = stats.get(f"disp/{used}")
    model_rate = 1000.0 / own.p50_ms if own else float("nan")
    growth = depth.big_run.rss_growth_mb()
    e2e.update(depth_ips=depth.per_second, model_ips=model_rate, peak_rss_mb=depth.big_run.peak_rss_mb,
               rss_growth_mb=growth if growth is not None else float("nan"), images=depth.items)
    result.lines.append(f"{depth.command} ({used}): {depth.per_second:.1f} images/s on {depth.items} {w}x{h} PNGs "
                        f"(decode + network + writing .npy/.png/.png), the network alone {model_rate:.1f}/s at its p50: "
                        f"{100 * depth.per_second / model_rate:.0f}% (other processes: {others:.2f} cores busy)")
    result.lines.append(f"peak RSS of undemon-infer depth over {depth.items} images: {depth.big_run.peak_rss_mb:.0f} MB "
                        f"(growth from 25-45% to 75-95% of the run: {'n/a' if growth is None else f'{growth:+.1f} MB'})")
    result.records.append(_record("disp", "undemon-infer depth", h, w, t, runs=depth.items, kind="end-to-end",
                                  images_per_s=depth.per_second, model_images_per_s=model_rate, precision=used,
                                  peak_rss_mb=depth.big_run.peak_rss_mb, rss_growth_mb=growth, other_cores=others))
    if (folder / MODEL_FILES["pose"]).is_file():
        log(f"end-to-end: undemon-infer odometry on {config.odometry_frames} {w}x{h} PNGs ...")
        meter = LoadMeter().start()
        odo = odometry_throughput(folder, sources, work, config.odometry_frames, t, few=few[1])
        others = meter.cores()
        e2e["odometry_fps"] = odo.per_second
        result.lines.append(f"{odo.command} (pose network only): {odo.per_second:.1f} frames/s on {odo.items} {w}x{h} PNGs "
                            f"(other processes: {others:.2f} cores busy)")
        result.records.append(_record("pose", "undemon-infer odometry", h, w, t, runs=odo.items, kind="end-to-end",
                                      frames_per_s=odo.per_second, peak_rss_mb=odo.big_run.peak_rss_mb,
                                      other_cores=others))
    return e2e
