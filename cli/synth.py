"""``undemon-synth``: render synthetic stereo street drives in the KITTI raw / odometry layouts."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from undemon.cli.common import run_cli, version_option

__all__ = ["main"]

_HELP = """Render synthetic rectified stereo drives with exact ground truth into OUT_DIR.

Street scenes (road, facades, parked cars, poles, trees) seen by a KITTI-like rig (baseline
0.54 m, intrinsics scaled from KITTI's to the image size) driving at 5-15 m/s, 10 Hz. Writes
left/right PNGs, 16-bit depth PNGs (m x 256, 0 = none), velodyne .bin scans, calibration,
poses and train/val/test split lists (OUT_DIR/splits/). Same --seed, same bytes.

\b
Layouts:
  raw       OUT_DIR/2000_01_01/2000_01_01_drive_NNNN_sync/image_02/data/%010d.png ...
  odometry  OUT_DIR/sequences/NN/image_2/%06d.png ..., OUT_DIR/poses/NN.txt

\b
Example:
  undemon-synth data/synth --sequences 6 --frames 200 --height 128 --width 256 --seed 1
"""


@click.command(help=_HELP, context_settings={"help_option_names": ["-h", "--help"]})
@version_option
@click.argument("out_dir", type=click.Path(path_type=Path, file_okay=True, dir_okay=True))
@click.option("--layout", type=click.Choice(["raw", "odometry", "both"]), default="both", show_default=True,
              help="Folder layout(s) to write.")
@click.option("--sequences", type=click.IntRange(min=1), default=4, show_default=True, help="Number of drives.")
@click.option("--frames", type=click.IntRange(min=1), default=100, show_default=True, help="Frames per drive (10 Hz).")
@click.option("--height", type=click.IntRange(min=8), default=256, show_default=True, help="Image height, pixels.")
@click.option("--width", type=click.IntRange(min=8), default=512, show_default=True, help="Image width, pixels.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Random seed.")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True,
              help="Processes rendering frames in parallel (the output does not depend on it).")
@run_cli
def main(out_dir: Path, layout: str, sequences: int, frames: int, height: int, width: int, seed: int,
         workers: int) -> None:
    from undemon.data.synth import generate
    from undemon.data.synth.writer import prepare_out_dir

    prepare_out_dir(out_dir)
    total = sequences * frames
    with click.progressbar(length=total, label="rendering", file=sys.stderr, show_pos=True) as bar:
        summary = generate(out_dir, layout=layout, sequences=sequences, frames=frames, height=height, width=width,
                           seed=seed, progress=lambda done, _total: bar.update(1), workers=workers)
    click.echo(f"wrote {summary.sequences} sequences x {summary.frames} frames ({summary.width}x{summary.height}, "
               f"{layout}) to {summary.out_dir}: {summary.files} files in {summary.seconds:.1f} s "
               f"({summary.frames_per_second:.1f} frames/s)")
