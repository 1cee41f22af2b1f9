"""The whole benchmark: latency side by side, FLOPs and floors, profiler, end-to-end, memory.

Imports point down: the runtime (``undemon.runtime``), the core contract (``undemon.model_format``),
and, lazily, the export package for the torch rows; never the CLI or the training package.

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
from undemon.bench.gemm import gemm_rate
from undemon.bench.machine import LoadMeter, MachineInfo, import_time, machine_info
from undemon.bench.processes import depth_throughput, odometry_throughput
from undemon.bench.profiling import profile_model
from undemon.bench.runners import (
    BACKEND_RUNTIMES,
    RUNTIMES,
    Runner,
    Skipped,
    backend_runner,
    floor_key,
    opencv_runner,
    torch_runner,
)
from undemon.bench.stats import LatencyStats, time_blocks
from undemon.bench.targets import Target, evaluate_targets
from undemon.errors import BadInputError, ModelError
from undemon.model_format import INT8_FILES, MODEL_FILES, ModelMetadata
from undemon.runtime.backends import openvino_available
from undemon.runtime.bundle import ModelBundle, default_model_dir
from undemon.runtime.session import default_threads

__all__ = ["BenchConfig", "BenchResult", "run_bench", "REQUIRED_KEYS", "NOT_JUDGED"]

REQUIRED_KEYS = ("model", "runtime", "height", "width", "threads", "p50_ms", "p90_ms", "min_ms", "runs")
#: what a run that does not judge the targets (``BenchConfig.judge_targets``) prints instead
NOT_JUDGED = ("not judged: a smoke test (--quick) has too few runs, images and frames for its figures to "
              "say anything about them; run without --quick")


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
    #: GEMM probes (``undemon.bench.gemm``); a backend's floor rate is its fastest
    gemm_probes: tuple[str, ...] = ("mm:2048", "conv:64:128:256", "conv:128:64:128", "conv:256:32:64",
                                    "conv:512:16:32")
    gemm_repeat: int = 5
    block: int = 5
    settle_s: float = 0.3
    import_repeat: int = 3
    work: Path | None = None
    #: compare the figures with the performance targets (off for a smoke test: too few runs,
    #: images and frames for its figures to say anything about them)
    judge_targets: bool = True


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
    from undemon.runtime.bundle import OnnxModel, wrong_kind

    meta = OnnxModel.open(path, 1, backend="onnxruntime").metadata
    if kind is not None and meta.kind != kind:
        raise ModelError(wrong_kind(path, meta.kind, kind))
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


def _runners(folder: Path, config: BenchConfig) -> tuple[list[Runner], list[Skipped]]:
    runners: list[Runner] = []
    skipped: list[Skipped] = []
    have_ov = openvino_available()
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
        for name in BACKEND_RUNTIMES:
            if name not in config.runtimes:
                continue
            backend, _, precision = name.rpartition("-")
            if backend == "openvino" and not have_ov:
                candidates.append(Skipped(kind, name, "openvino is not installed"))
            elif backend == "onnxruntime" and precision == "bf16":
                candidates.append(Skipped(kind, name, "onnxruntime's CPU provider has no bf16 path"))
            elif precision == "int8" and not int8.is_file():
                candidates.append(Skipped(kind, name, f"no {int8.name} (undemon-export --int8)"))
            else:
                candidates.append(backend_runner(kind, int8 if precision == "int8" else fp32, x, config.threads,
                                                 backend, precision))
        if "torch-eager" in config.runtimes:
            candidates.append(torch_runner(kind, fp32, x, config.threads))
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


METHOD = ("method: every network x runtime timed in the same loop, in rounds; in each round every runtime runs "
          "one block of {block} back-to-back timed runs after untimed runs for {warm:.0f} ms (at least one: the "
          "cores wake up from the pause), the order rotating each round; "
          "before each block the process sleeps {settle:.2f} s so that the previous runtime's spin-waiting threads "
          "(onnxruntime's pool, OpenMP) are idle: spin-waiting is the same for all, inside a runtime's own block only "
          "(the CPU time burnt late in the pause after a runtime's blocks is shown as 'spin ms'; ~0 = settled). "
          "floor = the network's FLOPs / that backend's fastest GEMM probe at that precision; "
          "'FLOOR BEATEN' = a min below it (the probe is then not the backend's fastest kernel).")


def _floors(config: BenchConfig, runners: Sequence[Runner], result: BenchResult,
            log: Callable[[str], None]) -> dict[tuple[str, str], float]:
    """Fastest GEMM probe rate (FLOP/s) of every (backend, precision) the runners use."""
    t = config.threads
    keys = sorted({floor_key(r.runtime) for r in runners} | {("numpy", "fp32")})
    rates: dict[tuple[str, str], float] = {}
    log(f"measuring {len(keys)} GEMM rates ({', '.join(config.gemm_probes)}) ...")
    for backend, precision in keys:
        try:
            rate, probe, each = gemm_rate(backend, precision, t, list(config.gemm_probes), config.gemm_repeat)
        except RuntimeError as exc:
            result.lines.append(f"gemm {backend}-{precision}: not measured ({exc})")
            continue
        rates[(backend, precision)] = rate
        result.lines.append(f"gemm {backend}-{precision}: {rate / 1e9:.0f} G{'OP' if precision == 'int8' else 'FLOP'}"
                            f"/s (fastest probe {probe}; " + ", ".join(f"{k} {v / 1e9:.0f}" for k, v in each.items())
                            + ")")
        result.records.append(_record("machine", f"gemm-{backend}-{precision}", None, None, t, gflops=rate / 1e9,
                                      probe=probe, probes={k: v / 1e9 for k, v in each.items()}))
    return rates


def _setup_lines(config: BenchConfig, folder: Path, label: str, info: MachineInfo,
                 result: BenchResult) -> tuple[list[str], dict[str, str]]:
    """The report's head (date, machine, model, threads) and what undemon-infer loads here; returns
    (the model kinds in ``folder``, kind -> the backend-precision that loads by default)."""
    t = config.threads
    out = result.lines
    for kind, name in MODEL_FILES.items():  # readable and of the right kind, before any measurement
        if (folder / name).is_file():
            _metadata(folder / name, kind)
    out += [f"undemon-bench, {datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}",
            f"machine: {info.describe()}", f"model: {label} ({folder})", f"threads: {t}"]
    result.records.append(_record("machine", "info", None, None, t, cpu=info.cpu, cores=info.cores,
                                  flags=list(info.flags), versions=info.versions))
    kinds = [k for k in ("disp", "pose") if (folder / MODEL_FILES[k]).is_file()]
    loaded = ModelBundle.load(folder, need=kinds, threads=t)  # what undemon-infer loads here (auto, auto)
    chosen = {k: f"{loaded.get(k).backend}-{loaded.get(k).precision}" for k in kinds}
    out.append(f"undemon-infer loads: {loaded.describe()}")
    result.records.append(_record("runtime", "auto-choice", None, None, t, choice=chosen, line=loaded.describe()))
    return kinds, chosen


def _flops_lines(folder: Path, kinds: list[str], threads: int,
                 result: BenchResult) -> tuple[dict[str, int], dict[str, tuple[int, int]]]:
    """(kind -> FLOPs of one inference, kind -> input (height, width)), reported and recorded."""
    flops = {k: sum(layer.flops for layer in count_flops_file(folder / MODEL_FILES[k])) for k in kinds}
    sizes = {k: (_metadata(folder / MODEL_FILES[k]).input_height, _metadata(folder / MODEL_FILES[k]).input_width)
             for k in kinds}
    for kind, f in flops.items():
        h, w = sizes[kind]
        result.lines.append(f"{kind}: {f / 1e9:.2f} GFLOP at {h}x{w} (Conv/Gemm MACs x 2)")
        result.records.append(_record(kind, "flops", h, w, threads, gflop=f / 1e9))
    return flops, sizes


def _latency_lines(config: BenchConfig, folder: Path, info: MachineInfo, flops: dict[str, int],
                   sizes: dict[str, tuple[int, int]], chosen: dict[str, str], result: BenchResult,
                   log: Callable[[str], None]) -> dict[str, LatencyStats]:
    """Time every network x runtime pair (``time_blocks``) against its FLOP floor; the table and
    its records. Returns the latency of each "model/runtime"."""
    t = config.threads
    out = result.lines
    runners, skipped = _runners(folder, config)
    rates = _floors(config, runners, result, log)
    log(f"timing {len(runners)} network/runtime pairs: {config.warmup} warm-up, then blocks of {config.block} "
        f"until {config.runs} runs each ...")
    meter = LoadMeter().start()
    timing = time_blocks({f"{r.model}/{r.runtime}": r.fn for r in runners}, config.runs, config.block,
                         config.settle_s, config.warmup)
    stats = timing.stats
    others = meter.cores()
    out.append("")
    out.append(METHOD.format(block=config.block, settle=config.settle_s, warm=timing.warm_ms))
    out.append(f"latency (other processes kept {others:.2f} of {info.cores} cores busy meanwhile; "
               f"p50 and p90 grow with that load, min less so):")
    result.records.append(_record("machine", "load-during-latency", None, None, t, other_cores=others,
                                  block=config.block, settle_s=config.settle_s))
    out.append(f"{'model':6s} {'runtime':18s} {'p50 ms':>8s} {'p90 ms':>8s} {'min ms':>8s} {'runs':>5s} "
               f"{'floor ms':>9s} {'spin ms':>8s}  vs fastest")
    best = {k: min(stats[f"{r.model}/{r.runtime}"].p50_ms for r in runners if r.model == k)
            for k in {r.model for r in runners}}
    for r in runners:
        s = stats[f"{r.model}/{r.runtime}"]
        h, w = sizes[r.model]
        rate = rates.get(floor_key(r.runtime))
        floor = 1000.0 * flops[r.model] / rate if rate else float("nan")
        beaten = s.min_ms < floor
        mark = ("  <- undemon-infer" if chosen.get(r.model) == r.runtime else "") + ("  FLOOR BEATEN" if beaten else "")
        out.append(f"{r.model:6s} {r.runtime:18s} {s.p50_ms:8.2f} {s.p90_ms:8.2f} {s.min_ms:8.2f} {s.runs:5d} "
                   f"{floor:9.2f} {timing.spin_ms[f'{r.model}/{r.runtime}']:8.1f}  "
                   f"{s.p50_ms / best[r.model]:5.2f}x{mark}")
        result.records.append(_record(r.model, r.runtime, h, w, t, s, file=r.file, precision=r.precision,
                                      gflop=flops.get(r.model, 0) / 1e9, note=r.note, floor_ms=floor,
                                      floor_beaten=bool(beaten), spin_ms=timing.spin_ms[f"{r.model}/{r.runtime}"],
                                      chosen_by_auto=chosen.get(r.model) == r.runtime))
    for s in skipped:
        out.append(f"{s.model:6s} {s.runtime:18s} skipped: {s.reason}")
        result.records.append(_record(s.model, s.runtime, None, None, t, skipped=s.reason))
    return stats


def _profile_lines(config: BenchConfig, folder: Path, sizes: dict[str, tuple[int, int]], result: BenchResult,
                   log: Callable[[str], None]) -> None:
    """onnxruntime's per-operator profile of the depth network's int8 and fp32 files (those present)."""
    out = result.lines
    out.append("")
    for kind in ("disp",):
        for name in (INT8_FILES[kind], MODEL_FILES[kind]):
            if (folder / name).is_file():
                log(f"profiling {name} (onnxruntime) ...")
                summary = profile_model(folder / name, config.threads, runs=min(config.runs, 10))
                out += summary.lines()
                result.records.append(_record(kind, f"profile-{name}", *sizes[kind], config.threads,
                                              profile=summary.as_dict()))


def _run(config: BenchConfig, work: Path, result: BenchResult, log: Callable[[str], None]) -> None:
    t = config.threads
    out = result.lines
    info = machine_info()
    folder, label = _model_dir(config, work, log)
    kinds, chosen = _setup_lines(config, folder, label, info, result)
    flops, sizes = _flops_lines(folder, kinds, t, result)
    stats = _latency_lines(config, folder, info, flops, sizes, chosen, result, log)
    if config.profile:
        _profile_lines(config, folder, sizes, result, log)
    out.append("")
    seconds = import_time(repeat=config.import_repeat)
    out.append(f"import undemon.runtime: {seconds:.3f} s (fresh interpreter, best of {config.import_repeat})")
    result.records.append(_record("runtime", "import", None, None, t, seconds=seconds))
    e2e: dict[str, float] = {}
    if config.end_to_end:
        e2e = _end_to_end(config, folder, work, chosen, result, log)
    out.append("")
    if not config.judge_targets:
        out.append(f"performance targets: {NOT_JUDGED}")
        return
    result.targets = evaluate_targets(stats, chosen, e2e, seconds, info.flags, sizes.get("disp"))
    out.append("performance targets:")
    out += [f"  {t_.line()}" for t_ in result.targets]


def _end_to_end(config: BenchConfig, folder: Path, work: Path, chosen: dict[str, str], result: BenchResult,
                log: Callable[[str], None]) -> dict[str, float]:
    from undemon.bench.prepare import synthetic_frames
    from undemon.bench.stages import decoder_costs, stage_costs
    from undemon.runtime.depth import DepthEstimator

    w, h = config.e2e_size
    t = config.threads
    sources = synthetic_frames(work / f"frames_{w}x{h}", 4 if config.e2e_baseline else 2, h, w, seed=5)
    few = (4, 3) if config.e2e_baseline else (0, 0)
    e2e: dict[str, float] = {}
    log("end-to-end: CPU time of each stage alone ...")
    estimator = DepthEstimator(ModelBundle.load(folder, need=("disp",), threads=t))
    costs = stage_costs(estimator, sources, cores=t, repeat=3 if config.e2e_baseline else 1)
    del estimator
    result.lines.append(f"undemon-infer depth, {w}x{h} PNGs, default outputs ({chosen.get('disp')}): {costs.line()}")
    decoders = decoder_costs(sources)
    result.lines.append("PNG decode (read_image) CPU ms per image, decoders alternating: "
                        + ", ".join(f"{name} {ms:.2f}" for name, ms in decoders.items()))
    result.records.append(_record("disp", "png decode", h, w, 1, runs=len(sources), kind="decode",
                                  decode_cpu_ms=decoders))
    log(f"end-to-end: undemon-infer depth on {config.e2e_images} {w}x{h} PNGs ...")
    meter = LoadMeter().start()
    depth = depth_throughput(folder, sources, work, config.e2e_images, t, few=few[0])
    others = meter.cores()
    growth = depth.big_run.rss_growth_mb()
    e2e.update(depth_ips=depth.per_second, bound_ips=costs.bound_per_s, outside_ms=costs.outside_network_ms,
               peak_rss_mb=depth.big_run.peak_rss_mb, rss_growth_mb=growth if growth is not None else float("nan"),
               images=depth.items)
    free_bound = costs.bound_per_s * max(t - others, 0.05) / t  # the cores other processes left free
    e2e["bound_free_ips"] = free_bound
    result.lines.append(f"{depth.command}: {depth.per_second:.1f} images/s on {depth.items} {w}x{h} PNGs "
                        f"(decode + network + depth + writing .npy/.jpg), "
                        f"{100 * depth.per_second / costs.bound_per_s:.0f}% "
                        f"of the {costs.bound_per_s:.1f}/s that the stage costs allow on {t} cores; other processes "
                        f"kept {others:.2f} cores busy meanwhile: on the {max(t - others, 0.05):.2f} cores left the "
                        f"bound is {free_bound:.1f}/s, reached {100 * depth.per_second / free_bound:.0f}%; "
                        f"{depth.big_run.stderr_first}")
    growth_text = "n/a" if growth is None else f"{growth:+.1f} MB"
    result.lines.append(f"peak RSS of undemon-infer depth over {depth.items} images: "
                        f"{depth.big_run.peak_rss_mb:.0f} MB (growth from 25-45% to 75-95% of the run: {growth_text})")
    result.records.append(_record("disp", "undemon-infer depth", h, w, t, runs=depth.items, kind="end-to-end",
                                  images_per_s=depth.per_second, bound_images_per_s=costs.bound_per_s,
                                  bound_free_cores_images_per_s=free_bound,
                                  stage_cpu_ms=costs.ms, outside_network_ms=costs.outside_network_ms,
                                  backend=depth.big_run.stderr_first, peak_rss_mb=depth.big_run.peak_rss_mb,
                                  rss_growth_mb=growth, other_cores=others))
    if (folder / MODEL_FILES["pose"]).is_file():
        log(f"end-to-end: undemon-infer odometry on {config.odometry_frames} {w}x{h} PNGs ...")
        meter = LoadMeter().start()
        odo = odometry_throughput(folder, sources, work, config.odometry_frames, t, few=few[1])
        others = meter.cores()
        e2e["odometry_fps"] = odo.per_second
        result.lines.append(f"{odo.command} (pose network only): {odo.per_second:.1f} frames/s on {odo.items} {w}x{h} "
                            f"PNGs (other processes: {others:.2f} cores busy); {odo.big_run.stderr_first}")
        result.records.append(_record("pose", "undemon-infer odometry", h, w, t, runs=odo.items, kind="end-to-end",
                                      frames_per_s=odo.per_second, peak_rss_mb=odo.big_run.peak_rss_mb,
                                      backend=odo.big_run.stderr_first, other_cores=others))
    return e2e
