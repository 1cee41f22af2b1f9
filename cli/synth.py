"""``undemon-synth``: render synthetic stereo street drives in the KITTI raw / odometry layouts."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from undemon.cli.common import Command, run_cli, version_option
from undemon.wording import counted

__all__ = ["main", "PRESET_NAMES"]

# The presets of undemon.data.synth.presets.PRESETS, named here so that --help needs no numpy.
PRESET_NAMES = ["train", "heldout", "heldout-wide", "train-close", "heldout-close", "train-tall", "heldout-tall",
                "train-leafy", "heldout-leafy", "train-terraced", "heldout-terraced", "train-narrow",
                "heldout-narrow", "train-lanes", "heldout-lanes", "city", "heldout-city", "road", "heldout-road",
                "traffic", "heldout-traffic", "kitti-mix", "heldout-kitti-mix"]

_HELP = """Render synthetic rectified stereo drives with exact ground truth into OUT_DIR.

Street scenes (road of 1-3 lanes a direction, facades with gaps, parked and stopped cars, poles,
trees, boxes, walls, obstacles 2-40 m ahead; no solid within 1 m of the camera's path) seen by a
KITTI-like rig (baseline 0.54 m, intrinsics scaled from KITTI's to the image size) at 10 Hz. Writes
left/right PNGs, 16-bit depth PNGs (m x 256, 0 = none), velodyne .bin scans, calibration, poses
(KITTI format, with the camera's pitch and roll) and train/val/test split lists (OUT_DIR/splits/).
Same --seed, same bytes.

\b
Presets (--preset):
  train         (default) 3 streets in 4 residential (one lane each way, cars parked nose to
                tail on both sides, houses behind front gardens, hedges, trees, street lights
                and sign posts, sun shadows), the rest wider town streets; per-drive lens
                effects (vignetting, blur, noise, JPEG) and auto exposure; speeds 0-20 m/s
                (0-2 m a frame) with stops and starts, curves of both signs down to 15 m
                radius, lane changes, bumps (pitch <= 1.5 deg, roll <= 1 deg), exposure jumps;
                facade photos brick, grass, gravel (scikit-image) + procedural textures.
  heldout       the train settings from random streams no train drive uses (any seed).
  heldout-wide  outside the training range, never train on it: no residential streets, mostly
                14-26 m/s, 2-3 lanes a direction, far facades, 12 m curves, stronger bumps and
                exposure jumps, facade photos moon, page, coins, rocket.
  train-close   train with half of the residential streets built closer: houses 1.8-3.5 m
                behind the sidewalk, fewer gaps, big garden trees every 4-12 m in front of
                them; drive i is train's drive i (same street, cars, light) with only a close
                street's frontage changed.
  heldout-close heldout, built as train-close.
  train-tall    train-close whose close streets have tall hedges (1.6-3.6 m, above the
                camera, instead of 0.7-1.9 m); drive i is train-close's drive i with only
                those hedges raised.
  heldout-tall  heldout-close, built as train-tall.
  train-leafy   train-tall with tall hedges in every residential street, close or not, half
                of them behind a low garden wall (0.4-1.3 m) at the sidewalk's edge; drive i
                is train-tall's drive i with only a residential street's gardens changed.
  heldout-leafy heldout-tall, built as train-leafy.
  train-terraced train-leafy with 60% of the sides of its residential streets built as a
                row of houses 8-17 m high (three to five storeys) flush with the sidewalk, few
                narrow gaps, a town street's boxes and low walls instead of gardens; drive i
                is train-leafy's drive i with only those sides changed.
  heldout-terraced heldout-leafy, built as train-terraced.
  train-narrow  train-terraced with half of the sides of its residential streets narrow: no
                parking, a sidewalk of 0.9-1.6 m and the frontage (rows, walls, hedges, houses)
                right behind it, no street trees; drive i is train-terraced's drive i where
                neither side is narrow.
  heldout-narrow heldout-terraced, built as train-narrow.
  train-lanes   train-narrow with 35% of its residential streets drawn as a one-lane lane
                (3.2-4.4 m, no painted lines, the camera on its centre, parked cars on the
                right of some): rows of garages with their doors, board fences 1.6-2.4 m
                high (a house behind some), tall hedges with a tree behind, houses flush
                with a sidewalk of 0.6-1.2 m; drive i is train-narrow's drive i where its
                street is not a lane.
  heldout-lanes heldout-narrow, built as train-lanes.
  city          2-3 lanes a direction, shop fronts 0-0.6 m behind the sidewalk (10-30 m high,
                windows, awnings), traffic lights at the crossings, street lights, pedestrians
                and cyclists, moving traffic, parked vans, box trucks, buses and trailers;
                bridges and underpasses over some drives (their shadows, the exposure opening).
  road          a country road through open fields (far horizon), woods and tree lines, with
                guard rails, fences, utility poles, traffic (oncoming and ahead, trucks) and
                some bridges and underpasses; 8-22 m/s.
  traffic       train's streets with moving cars: one 5-40 m ahead in the camera's lane in most
                drives, others oncoming and in the other lanes (passing right beside it), and
                parked and moving vans, box trucks, buses and trailers.
  kitti-mix     each drive one type, drawn as KITTI's raw drives are (approximately: city 30%,
                residential 40%, road 20%, campus and other 10%), with some traffic in each.
  heldout-city, heldout-road, heldout-traffic, heldout-kitti-mix: the same settings from random
                streams that no training preset uses (any seed).
Moving objects break a static scene (as KITTI's traffic does); they cover a moderate share of the
pixels. Held-out drives: render them with a heldout-* preset (their random streams are disjoint
from every training preset's for every --seed); keep those folders out of training.

\b
Layouts:
  raw       OUT_DIR/2000_01_01/2000_01_01_drive_NNNN_sync/image_02/data/%010d.png ...
  odometry  OUT_DIR/sequences/NN/image_2/%06d.png ..., OUT_DIR/poses/NN.txt
  plain     OUT_DIR/left/%06d.png, right/, calib.yaml, depth/, poses.txt (a rig's own folder;
            several drives: OUT_DIR/NN/left/ ...), what undemon-train reads from a stereo camera

\b
Example:
  undemon-synth data/synth --sequences 30 --frames 200 --height 128 --width 256 --seed 0
  undemon-synth data/heldout --preset heldout --sequences 4 --frames 200 --height 128 --width 256
  undemon-synth data/heldout-wide --preset heldout-wide --sequences 2 --frames 200 --height 128 --width 256
  undemon-synth data/mix --preset kitti-mix --sequences 30 --frames 200 --height 128 --width 256
"""


def _resumed(kept: int, sequences: int, complete: bool) -> str | None:
    """What ``--resume`` did with the render it found: ``kept`` of ``sequences`` drives kept, from a
    ``complete`` render (nothing was interrupted) or an interrupted one; None when it found none."""
    if complete and kept == sequences:
        return f"the render was already complete with {counted(kept, 'drive')}: nothing to render"
    if complete:
        return (f"the render was complete (nothing was interrupted): kept {counted(kept, 'drive')}, rendered "
                f"{counted(sequences - kept, 'more drive')}")
    if kept:
        return f"kept {counted(kept, 'finished drive')} of the interrupted render"
    return None


@click.command(cls=Command, help=_HELP, context_settings={"help_option_names": ["-h", "--help"]})
@version_option
@click.argument("out_dir", type=click.Path(path_type=Path, file_okay=True, dir_okay=True))
@click.option("--layout", type=click.Choice(["raw", "odometry", "both", "plain"]), default="both", show_default=True,
              help="Folder layout(s) to write.")
@click.option("--sequences", type=click.IntRange(min=1), default=4, show_default=True, help="Number of drives.")
@click.option("--frames", type=click.IntRange(min=1), default=100, show_default=True, help="Frames per drive (10 Hz).")
@click.option("--height", type=click.IntRange(min=8), default=256, show_default=True, help="Image height, pixels.")
@click.option("--width", type=click.IntRange(min=8), default=512, show_default=True, help="Image width, pixels.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Random seed.")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="Processes rendering frames in parallel (the output does not depend on it).")
@click.option("--preset", type=click.Choice(PRESET_NAMES), default="train",
              show_default=True, help="Distribution of the drives (see Presets above).")
@click.option("--textures", type=click.Choice(["photo", "procedural"]), default="photo", show_default=True,
              help="photo: photographic textures from scikit-image's bundled images beside the procedural "
                   "ones (needs scikit-image); procedural: procedural only.")
@click.option("--resume", is_flag=True,
              help="Finish an interrupted render into OUT_DIR: keep the drives it finished, render the rest "
                   "(the same options are needed; the result is the bytes of one uninterrupted render). A "
                   "complete render is kept, and extended to a larger --sequences; fewer drives than it holds "
                   "are refused.")
@run_cli
def main(out_dir: Path, layout: str, sequences: int, frames: int, height: int, width: int, seed: int,
         workers: int, preset: str, textures: str, resume: bool) -> None:
    from undemon.data.synth import generate
    from undemon.data.synth.writer import prepare_out_dir

    prepare_out_dir(out_dir)
    if resume:  # other options than the interrupted render's: one line now, not after the progress label
        from undemon.data.synth.resume import check_resumable

        check_resumable(out_dir, layout, preset, textures == "photo", seed, frames, height, width, sequences)
    total = sequences * frames
    with click.progressbar(length=total, label="rendering", file=sys.stderr, show_pos=True) as bar:
        try:
            summary = generate(out_dir, layout=layout, sequences=sequences, frames=frames, height=height,
                               width=width, seed=seed, progress=lambda done, _total: bar.update(done - bar.pos),
                               workers=workers, preset=preset, photos=textures == "photo", resume=resume)
        except KeyboardInterrupt:
            click.echo(f"\nthe drives finished so far are kept in {out_dir}; the same command with --resume "
                       f"renders the rest", err=True)
            raise
    if resume:
        said = _resumed(summary.kept, summary.sequences, summary.resumed_complete)
        if said:
            click.echo(said)
    click.echo(f"wrote {counted(summary.sequences, 'sequence')} x {counted(summary.frames, 'frame')} "
               f"({summary.width}x{summary.height}, "
               f"{layout}, preset {preset}) to {summary.out_dir}: {summary.files} files in {summary.seconds:.1f} s "
               f"({summary.frames_per_second:.1f} frames/s)")
