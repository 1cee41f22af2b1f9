"""The paper's networks (PyTorch): ``DispNet`` (disparity) and ``PoseNet`` (ego-motion)."""

from undemon.nets.disp_net import DispNet
from undemon.nets.pose_net import PoseNet

__all__ = ["DispNet", "PoseNet"]
