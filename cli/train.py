"""`undemon-train`: the paper's recipe on a KITTI raw / odometry root (or the synthetic data)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from undemon.cli.common import Command, run_cli, version_option
from undemon.errors import BadInputError
from undemon.precision import TRAINING as TRAINING_PRECISIONS

EXAMPLES = """
\b
Examples:
  undemon-synth data/synth --sequences 6 --frames 200
  undemon-train --data data/synth --out runs/small --width-mult 0.25 --height 128 --width 256 --steps 5000
  undemon-train --data data/synth --out runs/small --resume          # continue after a stop
  undemon-train --data my_rig/ --out runs/tuned --init models/default --steps 2000   # fine-tune
  undemon-train --data stereo.mcap --left-topic /stereo/left/image_rect --right-topic /stereo/right/image_rect \
      --out runs/bag --init models/default --steps 2000           # a stereo ROS 2 bag
  torchrun --nproc_per_node 2 -m undemon.cli.train --data /kitti/raw --out runs/paper   # DDP
"""


@click.command(cls=Command, epilog=EXAMPLES,
               context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@version_option
@click.option("--data", "data", type=click.Path(path_type=Path), required=True,
              help="KITTI raw root (DATE/..._sync), KITTI odometry root (sequences/NN), a plain stereo folder "
                   "(left/, right/, calib.yaml; or <drive>/left ...; the generator writes all of them), or a stereo "
                   "ROS 2 bag (with --left-topic and --right-topic).")
@click.option("--left-topic", default=None, metavar="TOPIC",
              help="The left camera's rectified image topic of a bag --data; its CameraInfo beside it.")
@click.option("--right-topic", default=None, metavar="TOPIC",
              help="The right camera's: its CameraInfo's P gives the baseline (P[0,3] = -fx * baseline).")
@click.option("--pair-tolerance", type=click.FloatRange(min=0), default=None, metavar="MS",
              help="Largest stamp difference of a left and right frame paired (milliseconds) [a quarter of the "
                   "left frame interval].")
@click.option("--out", "out", type=click.Path(path_type=Path), required=True,
              help="Run folder: checkpoints step_*.pt and last.pt, log.jsonl.")
@click.option("--config", "config", type=click.Path(path_type=Path), default=None,
              help="TOML file with training options (top level or a [train] table); flags override it.")
@click.option("--steps", type=int, default=None, help="Total optimisation steps [paper: 200000].")
@click.option("--batch-size", type=int, default=None, help="Images per step per process [4].")
@click.option("--height", type=int, default=None, help="Training height, multiple of 128 [256].")
@click.option("--width", type=int, default=None, help="Training width, multiple of 128 [512].")
@click.option("--width-mult", type=float, default=None,
              help="Channel multiplier; 1.0 = paper size [1.0]. With --init, a larger one widens the weights' "
                   "DispNet: the same disparities before the first step, new channels that start silent.")
@click.option("--decoder-norm", type=click.Choice(["none", "group"]), default=None,
              help="Normalisation after each DispNet decoder conv: none (the paper) or GroupNorm [none].")
@click.option("--colour-augment", type=click.Choice(["paper", "wide"]), default=None,
              help="Colour augmentation: the paper's brightness, gamma and colour changes, or those plus "
                   "contrast and saturation (wide), for models that meet real photographs [paper].")
@click.option("--sharpness-augment/--no-sharpness-augment", default=None,
              help="Also blur or sharpen half the training snippets (Gaussian sigma 0.5-1.5 px, or an unsharp "
                   "mask), so that depth is not read from how fine the texture is [off].")
@click.option("--grey-augment", type=float, default=None, metavar="SHARE",
              help="Share of training snippets turned grey (each image's grey level in all three channels, "
                   "as a grey camera's frames are run), so that one model serves colour and grey cameras "
                   "[0].")
@click.option("--flip-about", type=click.Choice(["centre", "principal-point"]), default=None,
              help="The flip augmentation mirrors about the image centre (the paper; a camera whose principal "
                   "point is off centre then looks like two cameras) or about the principal point, to the "
                   "nearest pixel [centre].")
@click.option("--pose-width-mult", type=float, default=None,
              help="PoseNet channel multiplier [same as --width-mult]; 1.0 = paper size.")
@click.option("--pose-translation-scale", type=float, default=None,
              help="Factor on the PoseNet's translation head [1.0; the paper: 0.1, which leaves the steps near "
                   "zero for thousands of steps at lr 1e-4 (benchmarks/training.md)].")
@click.option("--snippet", type=click.Choice(["2", "3", "5"]), default=None, help="Frames per snippet [3].")
@click.option("--frame-step", type=int, default=None,
              help="Frames between a snippet's frames [1]; a 30 fps camera: 3 (KITTI is 10 Hz).")
@click.option("--lr", type=float, default=None, help="Adam learning rate [1e-4].")
@click.option("--device", type=str, default=None, help="auto (CUDA when present), cpu, cuda, cuda:1 [auto].")
@click.option("--precision", type=click.Choice(TRAINING_PRECISIONS), default=None,
              help="Networks' arithmetic. auto: bf16 autocast on a CPU with AMX-BF16 or AVX512-BF16, fp32 on "
                   "other CPUs, mixed precision on CUDA [auto]. Losses and weights stay fp32.")
@click.option("--compile-loss/--no-compile-loss", default=None,
              help="torch.compile the loss (SSIM, Charbonnier, warps and their backward): ~1.8x faster training "
                   "steps on a CPU after 2-3 minutes of compilation per start; needs a C++ compiler [off].")
@click.option("--threads", type=int, default=None, help="CPU threads per process; 0 = all cores [0].")
@click.option("--log-every", type=int, default=None,
              help="Steps between progress lines (and one after the first step) [20].")
@click.option("--checkpoint-every", type=int, default=None, help="Steps between checkpoints [1000].")
@click.option("--val-every", type=int, default=None, help="Steps between validations [1000].")
@click.option("--stereo-only", is_flag=True, default=False, help="Drop the temporal (pose) loss.")
@click.option("--freeze-disp", is_flag=True, default=None,
              help="Keep the DispNet's weights from --init fixed and train the PoseNet alone, on the temporal "
                   "loss: a pose network for a depth network you keep. The DispNet's backward pass is "
                   "skipped.")
@click.option("--mirror-consistency", type=float, default=None,
              help="Weight of a pose term: the motion of each snippet's left-right mirror (about the principal "
                   "point), mirrored back, must match the snippet's own; metres and degrees; 0 = off [0].")
@click.option("--stereo-warmup", type=float, default=None,
              help="Fraction of the steps trained on the stereo loss alone; the temporal loss joins after [0].")
@click.option("--full-res-loss/--per-scale-loss", default=None,
              help="Reconstruct every scale at the input size from the upsampled disparity (monodepth2), or "
                   "at each scale's own size (the paper) [per-scale].")
@click.option("--loss-scales", type=int, default=None, metavar="N",
              help="The DispNet's scales in the loss, the finest first: 4 (the paper) down to 1 (the full "
                   "resolution alone) [4].")
@click.option("--far-gradient-gain", type=float, default=None, metavar="G",
              help="Raise the disparity gradient of far pixels (below 0.08 of the width) by up to G times, "
                   "undoing the sigmoid head's flat slope there; the model's outputs are unchanged [1: off].")
@click.option("--time-budget", type=float, default=None,
              help="Stop (with a checkpoint) after this many minutes; --resume continues.")
@click.option("--stop-at", type=int, default=None,
              help="Stop (with a checkpoint) at this step, keeping the schedule of --steps; --resume continues.")
@click.option("--init", "init", type=click.Path(path_type=Path), default=None,
              help="Start from the weights of a checkpoint (.pt) or an exported model folder (the bundled "
                   "models/default too) with a fresh optimiser: fine-tuning, or training that adds up across "
                   "runs. The network's shape options come from it.")
@click.option("--resume", is_flag=True, default=False,
              help="Continue exactly from OUT/last.pt with its saved options (--steps may change the total; "
                   "--threads, --log-every and --compile-loss may change; other options given are ignored, "
                   "with a note).")
@run_cli
def main(data: Path, out: Path, config: Path | None, snippet: str | None, stereo_only: bool, time_budget: float | None,
         stop_at: int | None, init: Path | None, resume: bool, left_topic: str | None, right_topic: str | None,
         pair_tolerance: float | None, **options: Any) -> None:
    """Train DispNet + PoseNet without labels from stereo video (UnDEMoN).

    Spatial (left-right) and temporal (snippet) SSIM + L1 reconstruction under a generalised
    Charbonnier penalty, edge-aware smoothness, left-right consistency. Depth and poses are metric:
    the scale comes from the stereo baseline in the calibration files.
    """
    data = _bag_data(data, out, left_topic, right_topic, pair_tolerance)
    from undemon.data.plain_layout import training_notes
    from undemon.train.config import load_config
    from undemon.train.trainer import Trainer

    # every other option is the TrainConfig field of its name (tests/cli/test_train_cli.py checks it)
    overrides = {**options, "snippet": int(snippet) if snippet else None,
                 "use_temporal": False if stereo_only else None}
    weights = _init_weights(init, resume, config, overrides) if init is not None else None
    cfg = load_config(config, overrides)
    defaults = load_config(None, {})
    given = {k for k, v in overrides.items() if v is not None} | {  # flags, and what --config sets
        k for k in vars(cfg) if getattr(cfg, k) != getattr(defaults, k)}
    for note in training_notes(data, cfg.frame_step):
        click.echo(note, err=True)
    last = Trainer(cfg, data, out, resume=resume, resume_steps=options["steps"], init=weights, given=given).run(
        stop_at=stop_at, time_budget_s=time_budget * 60 if time_budget else None)
    click.echo(f"done: {last}", err=True)


def _init_weights(init: Path, resume: bool, config: Path | None, overrides: dict[str, Any]) -> Any:
    """The weights of ``--init`` (widened when a larger --width-mult is asked for); the network's
    shape options they carry fill ``overrides`` where neither a flag nor the --config file sets them
    (a shape given that differs: the Trainer refuses it)."""
    from undemon.train.config import config_file_values
    from undemon.train.init_weights import INIT_WITH_RESUME, load_init, widened

    if resume:
        raise BadInputError(INIT_WITH_RESUME)
    weights = load_init(init)
    in_file = config_file_values(config)  # a shape the file sets counts as given, as a flag does
    asked_width = overrides["width_mult"] if overrides["width_mult"] is not None else in_file.get("width_mult")
    if isinstance(asked_width, (int, float)) and asked_width > weights.net_config["width_mult"]:
        weights = widened(weights, float(asked_width))  # the same disparities; the new channels start silent
    for key, value in weights.net_config.items():
        if overrides.get(key) is None and key not in in_file:
            overrides[key] = value
    return weights


def _bag_data(data: Path, out: Path, left: str | None, right: str | None, tolerance_ms: float | None) -> Path:
    """``data``, or for a stereo ROS 2 bag its plain rig folder in ``out`` (converted once)."""
    from undemon.runtime.bag import image_topics, is_bag, listed

    if not is_bag(data):
        if left is not None or right is not None or tolerance_ms is not None:
            raise BadInputError(f"--left-topic / --right-topic / --pair-tolerance: {data} is not a ROS 2 bag (a "
                                "folder with metadata.yaml, a .db3 or .mcap file)")
        return data
    if left is None or right is None:
        topics = image_topics(data)
        raise BadInputError(f"{data}: a ROS 2 bag: give --left-topic and --right-topic (its image topics: "
                            f"{listed(topics) if topics else 'none'})")
    from undemon.runtime.stereo_bag import RIG_FOLDER, bag_rig

    tolerance_ns = None if tolerance_ms is None else round(tolerance_ms * 1e6)
    return bag_rig(data, left, right, out / RIG_FOLDER, tolerance_ns=tolerance_ns,
                   log=lambda line: click.echo(line, err=True))


if __name__ == "__main__":  # torchrun -m undemon.cli.train
    main()
