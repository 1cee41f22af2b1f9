"""`undemon-export`: a training checkpoint -> ONNX model folder for `undemon-infer` (needs torch)."""

from __future__ import annotations

from pathlib import Path

import click

from undemon.cli.common import Command, run_cli, version_option

__all__ = ["main"]

EXAMPLES = """
\b
Examples:
  undemon-export runs/small/last.pt --out export/
  undemon-export runs/small/last.pt --out export/ --check-image frame.png
  undemon-export runs/paper/last.pt --out export_hd/ --height 384 --width 1280 --with-right
  undemon-export runs/paper/last.pt --out export/ --int8 --calib kitti/sequences/ --calib-frames 64
  undemon-export models/default --out default_512/ --height 256 --width 512   # a model folder, resized
  undemon-infer depth frame.png --model export/      # then use it
\b
Writes OUT/disp.onnx (input 'image' [1,3,H,W] RGB float32 in [0,1]; output 'disp' [1,1,H,W],
disparity as a fraction of the image width), OUT/pose.onnx (input 'snippet' [1,3n,H,W], the
target frame first; output 'poses' [1,n-1,6] = tx ty tz rx ry rz of T_target->source, metres and
radians, R = Rz Ry Rx) and OUT/model.json (a summary). The ONNX metadata holds the input size
and convention, snippet length, training baseline and focal length, and the checkpoint's
SHA-256. Each graph passes onnx.checker and must match torch in onnxruntime within rtol 1e-3 /
atol 1e-5 on random and real inputs, or nothing is written. The checkpoint is loaded with
torch.load(weights_only=True): it cannot run code. CHECKPOINT may also be an exported model
folder: its fp32 weights are exported again (at another --height/--width, say); the depth network
is fully convolutional, so the same weights run at any multiple of 128.

--int8 --calib DIR also writes OUT/disp_int8.onnx (static QDQ int8, calibrated on the images
under DIR, ~2.5x faster on CPUs with VNNI); undemon-infer uses it when present. The int8 vs
fp32 difference on held-out frames is printed and kept in model.json. Give DIR the root of many
drives: the frames are taken evenly across it, and one drive's frames calibrated the bundled
model 5.5% worse in held-out Abs Rel than frames from all 26 (models/README.md).
"""


@click.command(cls=Command, epilog=EXAMPLES,
               context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@version_option
@click.argument("checkpoint", type=click.Path(path_type=Path))
@click.option("--out", "out", type=click.Path(path_type=Path), default=Path("export"), show_default=True,
              help="Output folder (created).")
@click.option("--height", type=int, default=None, help="Depth network input height, multiple of 128 [training size].")
@click.option("--width", type=int, default=None, help="Depth network input width, multiple of 128 [training size].")
@click.option("--with-right", is_flag=True, default=False, help="Also output the right disparity 'disp_right'.")
@click.option("--check-image", "check_images", multiple=True, type=click.Path(path_type=Path),
              help="Image for the torch/onnxruntime check (repeatable) [synthetic street frames].")
@click.option("--opset", type=click.IntRange(min=17), default=17, show_default=True, help="ONNX opset.")
@click.option("--int8", "int8", is_flag=True, default=False, help="Also write an int8 depth model (needs --calib).")
@click.option("--calib", "calib", type=click.Path(path_type=Path), default=None,
              help="Folder of real frames (searched recursively; frames are taken evenly across it) to "
                   "calibrate --int8 on: give the root of several drives, not one drive's folder.")
@click.option("--calib-frames", type=click.IntRange(min=1), default=16, show_default=True,
              help="Calibration frames used by --int8 (4 more are held out to measure the int8 error).")
@run_cli
def main(checkpoint: Path, out: Path, height: int | None, width: int | None, with_right: bool,
         check_images: tuple[Path, ...], opset: int, int8: bool, calib: Path | None, calib_frames: int) -> None:
    """Export an undemon training checkpoint (or a model folder) to ONNX (fp32, optionally int8) for the torch-free
    runtime."""
    from undemon.errors import BadInputError
    from undemon.export.exporter import export_checkpoint

    if int8 != (calib is not None):
        raise BadInputError("--int8 and --calib DIR go together (int8 needs real frames to calibrate on)")
    if calib is not None:
        from undemon.export.calibration import find_calibration_images

        find_calibration_images(calib)  # fail before the export if there is nothing to calibrate on
    result = export_checkpoint(checkpoint, out, height=height, width=width, with_right=with_right,
                               check_images=check_images, opset=opset, log=lambda m: click.echo(m, err=True))
    for note in result.notes:
        click.echo(f"note: {note}", err=True)
    files = [p.name for p in result.files]
    if int8 and calib is not None:
        from undemon.export.quantize import quantize_export

        files += [r.path.name for r in quantize_export(out, calib, count=calib_frames,
                                                       log=lambda m: click.echo(m, err=True))]
    click.echo(f"exported {', '.join(files)} to {out}")


if __name__ == "__main__":
    main()
