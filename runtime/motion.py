"""Ego-motion from a snippet of frames with the pose network.

For frames t_0..t_{n-1} in time order the target is c = (n - 1) // 2 (as in training); the
network sees [target, sources...] stacked on channels and returns, per source in time order,
T_{target->source} (maps points from the target camera into the source camera; metres).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from undemon.errors import BadInputError, ModelError
from undemon.runtime.bundle import ModelBundle, OnnxModel, wrong_kind
from undemon.runtime.centring import centring_shift, shift_columns
from undemon.runtime.image import ChannelOrder, to_network_input
from undemon.runtime.mirror import mirror_about
from undemon.runtime.transforms import mean_transform, mirror_transform, pose_vec_to_mat
from undemon.snippet import target_first_order

__all__ = ["PoseNetSource", "estimate_motion", "stack_pose_input", "stack_channels_last"]


class PoseNetSource:
    """Pose source backed by the ONNX pose model (see ``undemon.runtime.odometry.PoseSource``).

    ``prepare(frame)`` turns an image into its network input once, so that a frame shared by n
    windows is resized only once: [3, H, W], or [H, W, 3] where the session takes its input
    channels-last (OpenVINO; no transposes at all then); ``relative_poses(window)`` stacks a
    window's frames on channels and runs the network.

    ``mirror_average``: also run the network on the window mirrored left-right about the training
    camera's principal point (``undemon.runtime.mirror.mirror_about``) and return the mean of each
    motion and the mirrored window's motion mirrored back (twice the network time).

    ``centre_principal_point``: shift the window's frames so that the training camera's principal
    point lies on the image centre (``undemon.runtime.centring``: the same rays, so the motions
    are the camera's own; no extra network time). With ``mirror_average`` too, the
    shifted window is mirrored about the centre. A network trained with the flip about the
    principal point (metadata ``flip_about``) saw one principal point only: nothing is shifted
    then, and the attribute ``centre_principal_point`` is False.
    """

    def __init__(self, model: ModelBundle | OnnxModel, order: ChannelOrder = "rgb",
                 mirror_average: bool = False, centre_principal_point: bool = False) -> None:
        self.model = model.pose if isinstance(model, ModelBundle) else model
        if self.model.metadata.kind != "pose":
            raise ModelError(wrong_kind(self.model.path, self.model.metadata.kind, "pose"))
        self.snippet = self.model.metadata.snippet
        self.target_index = self.model.metadata.target_index
        self.order = order
        self.mirror_average = mirror_average
        # centred only where asked and the network was trained with the centre flip
        self.centre_principal_point = centre_principal_point and self.model.metadata.flip_about == "centre"
        self._shift = centring_shift(self.model.metadata.camera) if self.centre_principal_point else 0.0

    @property
    def channels_last(self) -> bool:
        """Whether ``prepare`` gives [H, W, 3] (the session takes NHWC) rather than [3, H, W]."""
        return self.model.channels_last

    def prepare(self, frame: np.ndarray) -> np.ndarray:
        """Network input of one frame, float32 [3, H_net, W_net] (or [H_net, W_net, 3], ``channels_last``)."""
        meta = self.model.metadata
        return to_network_input(frame, meta.input_height, meta.input_width, self.order,
                                channels_last=self.channels_last)[0]

    def prepared_from(self, network_input: np.ndarray) -> np.ndarray:
        """``prepare``'s result from a ``to_network_input`` array [1, 3, H_net, W_net] of the same size
        and channel order (a view: the depth network's input serves the pose network too)."""
        return network_input[0].transpose(1, 2, 0) if self.channels_last else network_input[0]

    def relative_poses(self, window: Sequence[Any]) -> np.ndarray:
        """[n-1, 4, 4] T_{target->source} for the n prepared frames of ``window`` (time order)."""
        if len(window) != self.snippet:
            raise BadInputError(f"the pose model needs {self.snippet} frames, got {len(window)}")
        cx = self.model.metadata.camera.cx
        if self.centre_principal_point:
            window = [shift_columns(f, self._shift, self.channels_last) for f in window]
            cx += self._shift
        poses = self._run(window)
        if self.mirror_average:
            mirrored = self._run([mirror_about(f, cx, self.channels_last) for f in window])
            poses = np.stack([mean_transform(np.stack([p, mirror_transform(m)])) for p, m in zip(poses, mirrored)])
        return poses

    def _run(self, window: Sequence[Any]) -> np.ndarray:
        x = stack_pose_input(window, self.target_index, self.channels_last)
        run = self.model.run_channels_last if self.channels_last else self.model.run
        vec = run(x, ["poses"])["poses"][0].astype(np.float64)
        if not np.isfinite(vec).all():
            raise ModelError(f"{self.model.path}: the pose model returned non-finite values")
        return pose_vec_to_mat(vec)


def stack_pose_input(frames: Sequence[np.ndarray], target_index: int, channels_last: bool = False) -> np.ndarray:
    """The pose network's input of n frames in time order, restacked target first
    (``undemon.snippet.target_first_order``): [1, 3n, H, W] of [3, H, W] frames, or with
    ``channels_last`` [1, H, W, 3n] of [H, W, 3] frames."""
    ordered = [frames[i] for i in target_first_order(len(frames), target_index)]
    return (stack_channels_last(ordered) if channels_last else np.concatenate(ordered, axis=0))[None]


def stack_channels_last(frames: Sequence[np.ndarray]) -> np.ndarray:
    """[H, W, 3n] float32 of n frames [H, W, 3] stacked on channels (``np.concatenate(axis=2)``).

    Each pixel's 3 floats are copied as one 12-byte item, where numpy's concatenate along the last
    axis copies float by float (several times slower for 3-channel frames).
    """
    arrays = [np.ascontiguousarray(f, dtype=np.float32) for f in frames]
    h, w, c = arrays[0].shape
    if any(a.shape != (h, w, c) for a in arrays):
        raise BadInputError(f"frames of one window differ in shape: {[a.shape for a in arrays]}")
    item = np.dtype((np.void, 4 * c))
    pixels = [a.reshape(h * w, c).view(item).reshape(h * w) for a in arrays]
    return np.stack(pixels, axis=1).view(np.float32).reshape(h, w, c * len(arrays))


def estimate_motion(frames: Sequence[np.ndarray], *, model: ModelBundle | OnnxModel | None = None,
                    order: ChannelOrder = "rgb") -> np.ndarray:
    """Relative poses of one snippet: [n-1, 4, 4] T_{target->source}, sources in time order.

    Args:
        frames: n images in time order (n = the model's snippet length), any size.
        model: bundle or pose model (None: the bundled default model).
    """
    if model is None:
        model = ModelBundle.load(None, need=("pose",))
    source = PoseNetSource(model, order)
    return source.relative_poses([source.prepare(f) for f in frames])
