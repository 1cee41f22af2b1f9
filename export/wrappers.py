"""Export wrappers: the exact inputs and outputs the runtime needs, nothing more (torch).

* ``DispExport``: ``image`` [1, 3, H, W] -> ``disp`` [1, 1, H, W], the finest-scale left disparity
  (fraction of width); with ``with_right`` also ``disp_right`` [1, 1, H, W].
* ``PoseExport``: ``snippet`` [1, 3n, H, W] (target first) -> ``poses`` [1, n-1, 6]
  (tx, ty, tz, rx, ry, rz of T_{target->source}, sources in time order).
"""

from __future__ import annotations

import torch
from torch import nn

from undemon.nets import DispNet, PoseNet

__all__ = ["DispExport", "PoseExport"]


class DispExport(nn.Module):
    """Finest left (and optionally right) disparity of a DispNet."""

    def __init__(self, net: DispNet, with_right: bool = False) -> None:
        super().__init__()
        self.net = net
        self.with_right = bool(with_right)

    @property
    def output_names(self) -> list[str]:
        """Graph output names."""
        return ["disp", "disp_right"] if self.with_right else ["disp"]

    def forward(self, image: torch.Tensor) -> torch.Tensor | tuple[torch.Tensor, torch.Tensor]:
        finest = self.net(image)[0]
        if self.with_right:
            return finest[:, 0:1], finest[:, 1:2]
        return finest[:, 0:1]


class PoseExport(nn.Module):
    """A PoseNet under the graph names the runtime expects."""

    output_names = ["poses"]

    def __init__(self, net: PoseNet) -> None:
        super().__init__()
        self.net = net

    def forward(self, snippet: torch.Tensor) -> torch.Tensor:
        return self.net(snippet)
