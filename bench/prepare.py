"""What a benchmark runs on when no export is given: synthetic frames and the paper-size network
with random weights (exported to fp32 ONNX, plus int8 calibrated on the synthetic frames).

Frames come from the project's synthetic street generator (``undemon.data.synth``, procedural
textures: numpy only).
The random-weight network needs torch (``undemon.export``). Both are cached in a work folder:
a second run with the same folder reuses them.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from undemon.errors import BadInputError
from undemon.wording import install_hint

__all__ = ["synthetic_frames", "random_init_model", "PAPER_CONFIG", "kitti_camera"]

#: the paper's networks (31.6M + 4.28M parameters), 3-frame snippets
PAPER_CONFIG = {"width_mult": 1.0, "snippet": 3}
_KITTI = (1242, 375, 721.5377, 721.5377, 609.5593, 172.854)


def kitti_camera(width: int, height: int) -> dict[str, float]:
    """KITTI's left colour camera scaled to ``width`` x ``height`` (pixels)."""
    w0, h0, fx, fy, cx, cy = _KITTI
    return {"fx": fx * width / w0, "fy": fy * height / h0, "cx": cx * width / w0, "cy": cy * height / h0,
            "width": width, "height": height}


def synthetic_frames(folder: Path, count: int, height: int, width: int, seed: int = 0) -> list[Path]:
    """``count`` consecutive synthetic street frames (left camera PNGs, ``width`` x ``height``) of one
    drive in ``folder`` (rendered once, then reused), procedural textures only: the same frames
    whatever is installed (the photographic ones need scikit-image, part of the train extra)."""
    images = folder / "sequences" / "00" / "image_2"
    existing = sorted(images.glob("*.png")) if images.is_dir() else []
    if len(existing) >= count:
        return existing[:count]
    from undemon.data.synth import generate

    generate(folder, layout="odometry", sequences=1, frames=count, height=height, width=width, seed=seed, photos=False)
    found = sorted(images.glob("*.png"))
    if len(found) < count:
        raise BadInputError(f"{folder}: the synthetic generator wrote {len(found)} of {count} frames")
    return found[:count]


def _cached(model_dir: Path, height: int, width: int) -> bool:
    summary = model_dir / "model.json"
    if not (summary.is_file() and (model_dir / "disp_int8.onnx").is_file()):
        return False
    try:
        config = json.loads(summary.read_text(encoding="utf-8"))["config"]
    except (OSError, ValueError, KeyError):
        return False
    return (config.get("height"), config.get("width"), config.get("width_mult")) == (height, width, 1.0)


def random_init_model(work: Path, height: int, width: int, calib_dir: Path,
                      log: Callable[[str], None] = lambda _m: None) -> Path:
    """Export the paper-size DispNet + PoseNet with random weights at ``height`` x ``width`` into
    ``work/random_init_HxW`` (fp32 files, then ``disp_int8.onnx`` calibrated on ``calib_dir``).

    Raises:
        BadInputError: torch is not installed (the random network is built with it).
    """
    out = work / f"random_init_{height}x{width}"
    model_dir = out / "model"
    if _cached(model_dir, height, width):
        log(f"random-init model: reusing {model_dir}")
        return model_dir
    try:
        from undemon.export.quantize import quantize_export
        from undemon.export.random_init import export_random_init
    except ImportError as exc:
        raise BadInputError(f"--random-init builds the network with PyTorch and onnx ({exc.name} is not installed: "
                            f"{install_hint('train')}); pass --model DIR (an undemon-export folder) "
                            f"instead") from None

    config = {"height": height, "width": width, **PAPER_CONFIG}
    log(f"random-init model: exporting the paper-size networks ({height}x{width}) to {model_dir}")
    export_random_init(config, kitti_camera(width, height), 0.54, out / "random_init.pt", model_dir, log=log)
    quantize_export(model_dir, calib_dir, log=log)
    return model_dir
