"""Training configuration: the paper's recipe as defaults (docs/DESIGN.md section 7), TOML file + overrides."""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from undemon.data.augment import COLOUR_AUGMENTS, FLIP_CENTRES
from undemon.errors import BadInputError
from undemon.nets.disp_net import DECODER_NORMS
from undemon.nets.pose_net import TRANSLATION_SCALE
from undemon.precision import TRAINING

__all__ = ["TrainConfig", "load_config"]


@dataclass
class TrainConfig:
    """Every knob of a training run. Units: pixels for sizes, steps for schedules."""

    height: int = 256
    width: int = 512
    snippet: int = 3
    frame_step: int = 1  # frames between a snippet's frames (a 30 fps rig: 3 gives KITTI's 10 Hz)
    width_mult: float = 1.0
    min_channels: int = 16
    decoder_norm: str = "none"  # DispNet decoder: none (the paper) or group (GroupNorm; nets.disp_net)
    pose_width_mult: float | None = None  # None: same as width_mult
    pose_translation_scale: float = TRANSLATION_SCALE  # factor on the translation head (paper 0.1; nets.pose_net)
    batch_size: int = 4
    steps: int = 200_000
    # the authors' code; the paper's 1e-3 sat at near-zero disparity for 150 steps (benchmarks/training.md section 6)
    lr: float = 1e-4
    beta1: float = 0.9
    beta2: float = 0.99
    lr_milestones: tuple[float, ...] = (0.6, 0.8)  # halve at 3/5 and 4/5 of the steps
    lr_gamma: float = 0.5
    augment: bool = True
    # paper: its brightness, gamma, colour; wide: plus contrast and saturation (data.augment)
    colour_augment: str = "paper"
    sharpness_augment: bool = False  # also blur or sharpen the images, p = 0.5 (data.augment)
    grey_augment: float = 0.0  # share of snippets turned grey, in [0, 1] (data.augment)
    # the flip mirrors about the image centre (the paper) or the principal point (data.augment)
    flip_about: str = "centre"
    use_temporal: bool = True
    freeze_disp: bool = False  # keep the DispNet's weights (from --init) and train the PoseNet alone
    # weight of the pose network's mirror consistency (losses.mirror_consistency); 0 = off
    mirror_consistency: float = 0.0
    stereo_warmup: float = 0.0  # fraction of the steps trained on the stereo loss alone before the temporal one joins
    full_res_loss: bool = False  # every scale's reconstruction at the input size (monodepth2), not per-scale images
    loss_scales: int = 4  # the DispNet's scales in the loss, the finest first (the paper: all 4)
    far_gradient_gain: float = 1.0  # largest factor on a far pixel's disparity gradient (1 = off, the paper)
    use_lr_consistency: bool = True
    appearance_weight: float = 1.0  # lambda_ap of the spatial (stereo) term
    temporal_weight: float = 1.0
    smoothness_weight: float = 0.1
    lr_consistency_weight: float = 1.0
    charbonnier_alpha: float = 0.45
    charbonnier_eps: float = 1e-3
    ssim_alpha: float = 0.85
    seed: int = 0
    num_workers: int = 0
    cache_mb: int = 4096  # decoded training frames kept in memory when they all fit (0: off)
    checkpoint_every: int = 1000
    keep_checkpoints: int = 3
    val_every: int = 1000
    val_max_samples: int = 64
    log_every: int = 20
    device: str = "auto"
    amp: bool = True  # CUDA: mixed precision under --precision auto
    precision: str = "auto"  # auto | fp32 | bf16 of the networks (undemon.train.precision)
    compile_loss: bool = False  # torch.compile each scale's loss terms (undemon.losses.UndemonLoss)
    channels_last: bool = True  # DispNet in channels_last memory format when it runs in bf16 on a CPU
    threads: int = 0  # torch intra-op threads on CPU; 0 = all cores
    init: str = ""  # --init: the checkpoint or model folder the weights started from ("" = random)
    init_steps: int = 0  # training steps behind those weights (theirs and their own init's): steps add up
    extra: dict[str, Any] = field(default_factory=dict)

    def validate(self) -> TrainConfig:
        """Raise BadInputError on values that cannot train."""
        if self.height % 128 or self.width % 128 or self.height <= 0 or self.width <= 0:
            raise BadInputError(f"--height/--width must be positive multiples of 128, got {self.height}x{self.width}")
        if self.snippet not in (2, 3, 5):
            raise BadInputError(f"--snippet must be 2, 3 or 5, got {self.snippet}")
        if int(self.frame_step) != self.frame_step or self.frame_step < 1:
            raise BadInputError(f"--frame-step must be an integer >= 1, got {self.frame_step}")
        for name in ("batch_size", "steps", "checkpoint_every", "val_every", "log_every"):
            if getattr(self, name) <= 0:
                raise BadInputError(f"{name} must be positive, got {getattr(self, name)}")
        if self.precision not in TRAINING:
            raise BadInputError(f"--precision must be one of {', '.join(TRAINING)}, got {self.precision!r}")
        if self.decoder_norm not in DECODER_NORMS:
            raise BadInputError(f"--decoder-norm must be one of {', '.join(DECODER_NORMS)}, got {self.decoder_norm!r}")
        if not 0.0 <= self.grey_augment <= 1.0:
            raise BadInputError(f"--grey-augment must be a share in [0, 1], got {self.grey_augment}")
        if self.colour_augment not in COLOUR_AUGMENTS:
            raise BadInputError(f"--colour-augment must be one of {', '.join(COLOUR_AUGMENTS)}, "
                                f"got {self.colour_augment!r}")
        if self.flip_about not in FLIP_CENTRES:
            raise BadInputError(f"--flip-about must be one of {', '.join(FLIP_CENTRES)}, got {self.flip_about!r}")
        if self.threads < 0:
            raise BadInputError(f"--threads must be >= 0 (0 = all cores), got {self.threads}")
        if not 0.0 <= self.stereo_warmup < 1.0:
            raise BadInputError(f"--stereo-warmup must be a fraction of the steps in [0, 1), got {self.stereo_warmup}")
        if self.freeze_disp and (not self.use_temporal or self.stereo_warmup > 0):
            raise BadInputError("--freeze-disp trains the PoseNet alone on the temporal loss: "
                                "it cannot be combined with --stereo-only or --stereo-warmup")
        if not self.mirror_consistency >= 0:
            raise BadInputError(f"--mirror-consistency must be >= 0 (0 = off), got {self.mirror_consistency}")
        if self.mirror_consistency > 0 and not self.use_temporal:
            raise BadInputError("--mirror-consistency trains the PoseNet: it cannot be combined with --stereo-only")
        if self.loss_scales not in (1, 2, 3, 4):
            raise BadInputError(f"--loss-scales must be 1, 2, 3 or 4 (the DispNet's scales, finest first), "
                                f"got {self.loss_scales}")
        if not self.far_gradient_gain >= 1.0:
            raise BadInputError(f"--far-gradient-gain must be >= 1 (1 = off), got {self.far_gradient_gain}")
        if not self.width_mult > 0 or not self.lr > 0:
            raise BadInputError("width_mult and lr must be positive")
        return self

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["lr_milestones"] = list(self.lr_milestones)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "config") -> TrainConfig:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise BadInputError(f"{source}: unknown training option(s): {', '.join(unknown)}")
        values = dict(data)
        if "lr_milestones" in values:
            values["lr_milestones"] = tuple(values["lr_milestones"])
        return cls(**values)


def config_file_values(path: Path | None) -> dict[str, Any]:
    """The options a TOML config file sets (its top level or its ``[train]`` table); {} for None."""
    if path is None:
        return {}
    try:
        parsed = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BadInputError(f"{path}: config file not found") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise BadInputError(f"{path}: not a valid TOML file: {exc}") from None
    return dict(parsed.get("train", parsed))


def load_config(path: Path | None, overrides: dict[str, Any]) -> TrainConfig:
    """Defaults, then the TOML file (top level or a ``[train]`` table), then non-None ``overrides``."""
    data: dict[str, Any] = config_file_values(path)
    data.update({k: v for k, v in overrides.items() if v is not None})
    return TrainConfig.from_dict(data, str(path) if path else "options").validate()
