"""Training precision: which autocast dtype a device runs the networks in.

``auto``: on CUDA, the mixed precision of ``TrainConfig.amp`` (bf16 where the GPU has it, else
fp16 with a gradient scaler); on a CPU, bf16 where the CPU has native bf16 arithmetic (Intel
AMX-BF16, or AVX512-BF16 on Intel and AMD Zen 4), fp32 elsewhere. Only the networks run in
bf16; the losses (SSIM, warps, Charbonnier) and the optimizer stay fp32, and the weights are
fp32 master copies, so a checkpoint is the same format in either precision.
"""

from __future__ import annotations

from collections.abc import Collection

import torch

from undemon.cpu import BF16_FLAGS
from undemon.cpu import cpu_flags as read_cpu_flags
from undemon.errors import BadInputError
from undemon.precision import TRAINING

__all__ = ["PRECISIONS", "resolve_autocast_dtype"]

#: inference's choices but int8 (``undemon.precision``)
PRECISIONS = TRAINING


def resolve_autocast_dtype(precision: str, device: torch.device, cuda_amp: bool = True,
                           cpu_flags: Collection[str] | None = None) -> torch.dtype | None:
    """The autocast dtype for ``precision`` on ``device`` (None: plain fp32).

    ``cpu_flags``: the CPU's ISA flags [``undemon.cpu.cpu_flags()``].

    Raises BadInputError for an unknown precision, or bf16 on a device without it.
    """
    if precision not in PRECISIONS:
        raise BadInputError(f"--precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
    if precision == "fp32":
        return None
    if device.type == "cuda":
        if precision == "bf16":
            if not torch.cuda.is_bf16_supported():
                raise BadInputError("--precision bf16: this GPU has no bf16 support")
            return torch.bfloat16
        if not cuda_amp:
            return None
        return torch.bfloat16 if torch.cuda.is_bf16_supported() else torch.float16
    flags = read_cpu_flags() if cpu_flags is None else cpu_flags
    if precision == "bf16" or any(f in flags for f in BF16_FLAGS):
        return torch.bfloat16
    return None
