"""Widen a trained DispNet without changing what it computes (``undemon-train --init M --width-mult``).

Each conv of the wider network keeps the trained filters in its first output channels; the new
output channels get the wider network's own random (He) filters, and every conv reads the new
input channels with zero weights. So the old channels, and the disparities, are computed exactly
as before the first step, and the new channels join as training moves their zero weights (their
gradient is their activation times the upstream gradient, not zero). Channels of a concatenation
(up-conv output, encoder skip, upsampled disparity) keep the order of ``DispNet.forward``.

Only for a DispNet without a decoder normalisation: a GroupNorm's groups change with the width.
"""

from __future__ import annotations

import torch

from undemon.errors import BadInputError
from undemon.nets.disp_net import DispNet

__all__ = ["widen_disp_state"]

Segments = list[tuple[int, int]]  # (channels in the wider network, channels in the trained one) per input part


def _old_input_index(segments: Segments) -> torch.Tensor:
    """Positions, in the wider input, of the trained network's input channels (in their order)."""
    index, start = [], 0
    for n_new, n_old in segments:
        index.extend(range(start, start + n_old))
        start += n_new
    return torch.tensor(index, dtype=torch.long)


def widen_disp_state(trained: dict[str, torch.Tensor], trained_net: DispNet, wider: DispNet) -> dict[str, torch.Tensor]:
    """The state dict of ``wider`` that computes what ``trained`` (for ``trained_net``) computes.

    ``wider`` supplies the random filters of the new output channels; its own weights are not
    changed. Raises BadInputError when ``wider`` is narrower anywhere or either has a decoder
    normalisation.
    """
    if trained_net.decoder_norm != "none" or wider.decoder_norm != "none":
        raise BadInputError("widening a DispNet needs one without a decoder normalisation")
    trained_net.load_state_dict(trained, strict=True)
    state = {k: v.detach().clone() for k, v in wider.state_dict().items()}
    for prefix, parts in wider.input_parts.items():
        segments = list(zip(parts, trained_net.input_parts[prefix]))
        w_old, b_old = trained[f"{prefix}.weight"], trained[f"{prefix}.bias"]
        w_new = state[f"{prefix}.weight"]
        out_old = w_old.shape[0]
        if w_new.shape[0] < out_old or w_new.shape[1] < w_old.shape[1]:
            raise BadInputError(f"--width-mult {wider.width_mult} is narrower than the weights' "
                                f"{trained_net.width_mult} at {prefix}: widening only adds channels")
        index = _old_input_index(segments)
        assert len(index) == w_old.shape[1] and int(index.max()) < w_new.shape[1], prefix
        w_new[:out_old] = 0.0  # the trained outputs read nothing from the new inputs ...
        w_new[:out_old, index] = w_old  # ... and what they read before from the old ones
        state[f"{prefix}.bias"][:out_old] = b_old
    return state
