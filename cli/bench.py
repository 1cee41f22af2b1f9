"""`undemon-bench`: latency of the depth and pose networks side by side, end-to-end rates, memory."""

from __future__ import annotations

import json
from pathlib import Path

import click

from undemon.backend_names import CHOICES as BACKEND_CHOICES
from undemon.bench.runners import BACKEND_RUNTIMES, RUNTIMES
from undemon.cli.common import Command, check_output_files, model_option, run_cli, threads_option, version_option
from undemon.precision import CHOICES as PRECISION_CHOICES

__all__ = ["main"]

EXAMPLES = """
\b
Examples:
  undemon-bench --random-init                   # the paper-size network, random weights, 256x512
  undemon-bench --model export/ --json bench.json
  undemon-bench --model export/ --threads 1 --runs 50 --no-end-to-end
  undemon-bench --backend openvino --precision int8 --no-end-to-end   # one backend x precision
  undemon-bench --random-init --work ~/.cache/undemon-bench   # keep and reuse the generated model
  undemon-bench --model export/ --quick                       # smoke test, seconds on a small model
\b
What it measures, in this order:
  * the machine (CPU, ISA flags, versions), which backend and precision undemon-infer loads here
    (auto), the networks' FLOPs (Conv/Gemm shapes of the ONNX graphs);
  * the GEMM rate of every backend x precision in use: 3x3 convolutions and a square matmul run
    by that backend (fresh process, threads pinned); its fastest probe gives the floor
    (FLOPs / rate) of each latency row; a row whose min beats its floor is flagged;
  * latency of the depth (disp) and pose networks, every backend x precision side by side:
    onnxruntime-fp32 / -int8 and openvino-fp32 / -bf16 / -int8 (the runtime's own sessions,
    as undemon-infer --backend B --precision P runs them), torch-eager (the same weights, when
    torch is installed) and opencv-dnn (cv2.dnn on the fp32 file); rows that cannot run are
    reported with the reason. Timed in interleaved blocks: in each round every runtime runs a
    block of 5 back-to-back runs (after one untimed run), the order rotating each round, with a
    pause before each block so that no runtime's spin-waiting threads run into another's block
    (the CPU burnt late in that pause is shown as 'spin ms'); p50 / p90 / min in milliseconds;
  * onnxruntime's profiler on the int8 and fp32 depth networks: time by op type and node;
  * `import undemon.runtime` time; end to end: the CPU time per image of every stage of
    undemon-infer depth alone (decode, resize, network, depth, each default output) on 1242x375
    PNGs and the rate 2 cores allow from it, beside the rate the depth job reaches on a folder
    (images/s including decoding and writing, start-up excluded), its peak RSS and RSS growth,
    and the odometry job (frames/s);
  * the package's performance targets, met or missed and by how much (not judged by a --quick
    run: its few runs and images say nothing about them).
\b
Models: --model DIR (an undemon-export folder: disp.onnx, pose.onnx, optional disp_int8.onnx),
--random-init (the paper-size networks with random weights, exported to fp32 and int8
calibrated on synthetic street frames; needs torch), or else the bundled default model.
--json FILE writes a list of records; each has model, runtime, height, width, threads, p50_ms,
p90_ms, min_ms, runs (null where a figure does not apply) and more fields per kind.
Runs with only the runtime installed (no torch, no onnx: those rows are skipped).
Benchmark on a quiet machine: other processes inflate every figure (the ratios hold better).
"""


@click.command(cls=Command, epilog=EXAMPLES,
               context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@version_option
@model_option()
@click.option("--random-init", is_flag=True, default=False,
              help="Benchmark the paper-size networks with random weights (needs torch).")
@click.option("--height", type=click.IntRange(min=128), default=256, show_default=True,
              help="Input height of the --random-init networks (multiple of 128).")
@click.option("--width", type=click.IntRange(min=128), default=512, show_default=True,
              help="Input width of the --random-init networks (multiple of 128).")
@click.option("--runs", type=click.IntRange(min=1), default=20, show_default=True, help="Timed runs per runtime.")
@click.option("--warmup", type=click.IntRange(min=0), default=3, show_default=True, help="Untimed runs first.")
@threads_option(what="Threads for every runtime")
@click.option("--runtime", "runtimes", multiple=True, type=click.Choice(list(RUNTIMES)),
              help="Only these runtimes (repeatable) [all].")
@click.option("--backend", type=click.Choice(BACKEND_CHOICES), default="auto", show_default=True,
              help="Only this backend's rows (and no torch / OpenCV rows); auto = every installed backend.")
@click.option("--precision", type=click.Choice(PRECISION_CHOICES), default="auto", show_default=True,
              help="Only this precision's backend rows; auto = every precision.")
@click.option("--end-to-end/--no-end-to-end", default=True, show_default=True,
              help="Run undemon-infer depth / odometry on a folder of PNGs.")
@click.option("--images", type=click.IntRange(min=2), default=1000, show_default=True,
              help="Images of the end-to-end depth run (its peak RSS is reported).")
@click.option("--frames", type=click.IntRange(min=4), default=200, show_default=True,
              help="Frames of the end-to-end odometry run.")
@click.option("--profile/--no-profile", default=True, show_default=True,
              help="Run onnxruntime's profiler on the depth networks.")
@click.option("--work", type=click.Path(path_type=Path), default=None,
              help="Keep generated models and frames here and reuse them next time [a temporary folder].")
@click.option("--json", "json_path", type=click.Path(path_type=Path), default=None, help="Write the records to FILE.")
@click.option("--quick", is_flag=True, default=False,
              help="Smoke test: 3 runs, 1 warm-up, small GEMMs, no profile, 4 images / 5 frames of 256x128 end "
                   "to end (start-up included), the performance targets not judged; --runs, --warmup, "
                   "--images, --frames and --profile given explicitly keep their values.")
@run_cli
def main(model: Path | None, random_init: bool, height: int, width: int, runs: int, warmup: int, threads: int | None,
         runtimes: tuple[str, ...], backend: str, precision: str, end_to_end: bool, images: int, frames: int,
         profile: bool, work: Path | None,
         json_path: Path | None, quick: bool) -> None:
    """Benchmark the undemon networks: every backend x precision, PyTorch eager and OpenCV dnn side by side."""
    from undemon.atomic import atomic_write_text
    from undemon.bench.suite import BenchConfig, BenchResult, run_bench
    from undemon.errors import BadInputError
    from undemon.runtime.session import default_threads

    if model is not None and random_init:
        raise BadInputError("--model and --random-init exclude each other")
    if height % 128 or width % 128:
        raise BadInputError(f"--height/--width must be multiples of 128, got {height}x{width}")
    check_output_files(json_path)  # before minutes of measurements
    if work is not None:
        from undemon.runtime.writers import check_output_dir

        check_output_dir(work)
    config = BenchConfig(model=model, random_init=random_init, height=height, width=width, runs=runs, warmup=warmup,
                         threads=threads or default_threads(), profile=profile, end_to_end=end_to_end,
                         e2e_images=images, odometry_frames=frames, work=work)
    selected = tuple(runtimes) if runtimes else RUNTIMES
    if backend != "auto" or precision != "auto":
        selected = tuple(r for r in selected if r in BACKEND_RUNTIMES
                         and r.startswith(backend if backend != "auto" else "")
                         and r.endswith(precision if precision != "auto" else ""))
        if not selected:
            raise BadInputError(f"no runtime matches --backend {backend} --precision {precision} --runtime ...")
    config.runtimes = selected
    if quick:  # the smoke-test sizes, except where the user said otherwise
        given = {name for name in ("runs", "warmup", "images", "frames", "profile")
                 if click.get_current_context().get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE}
        config.runs = runs if "runs" in given else min(runs, 3)
        config.warmup = warmup if "warmup" in given else min(warmup, 1)
        config.profile = profile if "profile" in given else False
        config.e2e_images = images if "images" in given else min(images, 4)
        config.odometry_frames = frames if "frames" in given else min(frames, 5)
        config.gemm_probes, config.gemm_repeat, config.block, config.settle_s = ("mm:512", "conv:64:32:64"), 2, 3, 0.05
        config.import_repeat = 1
        config.e2e_size, config.e2e_baseline = (256, 128), False
        config.judge_targets = False
    result = BenchResult(emit=click.echo)
    try:  # SIGTERM / Ctrl-C arrive as KeyboardInterrupt (run_cli: exit 143 / 130)
        run_bench(config, log=lambda m: click.echo(m, err=True), result=result)
    finally:  # an interrupted or failed run still leaves the records measured so far
        if json_path is not None and result.records:
            atomic_write_text(json_path, json.dumps(result.records, indent=2) + "\n")
            click.echo(f"records: {json_path}", err=True)


if __name__ == "__main__":
    main()
