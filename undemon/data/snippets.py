"""Stereo snippet datasets over the two KITTI layouts (PyTorch ``Dataset``).

A sample is one snippet of n consecutive frames in time order, target index c = (n - 1) // 2:
``left``, ``right``: [n, 3, H, W] float32 RGB in [0, 1] at the training size; ``K``: [3, 3] at the
training size; ``baseline``: [] metres; ``index``: the sample's index. Augmentation (DESIGN.md
section 5) is seeded per (epoch seed, sample), so data order and augmentation replay exactly on
resume.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from undemon.camera import Camera
from undemon.data.augment import augment_snippet
from undemon.errors import BadInputError
from undemon.formats.image_check import image_size_from_header

__all__ = ["SnippetSource", "StereoSnippets", "read_rgb"]


@dataclass(frozen=True)
class SnippetSource:
    """One snippet on disk: n left and n right image paths in time order, the camera and baseline.

    ``gt_depth`` optionally names the target frame's ground-truth depth PNG (metres x 256).
    """

    left: tuple[Path, ...]
    right: tuple[Path, ...]
    camera: Camera
    baseline_m: float
    gt_depth: Path | None = None
    velodyne: Path | None = None


def read_rgb(path: Path) -> np.ndarray:
    """Read an image as RGB uint8 [H, W, 3]; BadInputError naming the file if unreadable."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise BadInputError(f"{path}: cannot read image ({exc.strerror or exc})") from None
    image_size_from_header(data, path)  # truncated / corrupt PNG or JPEG: a message, nothing from libpng
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR) if data else None
    if image is None:
        raise BadInputError(f"{path}: cannot read image (empty or not an image)")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def _to_tensor(image: np.ndarray, height: int, width: int) -> np.ndarray:
    """uint8 [h, w, 3] -> float32 [3, height, width] in [0, 1] (area resize when shrinking)."""
    if image.shape[:2] != (height, width):
        shrink = image.shape[0] > height or image.shape[1] > width
        image = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    return np.ascontiguousarray(image.transpose(2, 0, 1), dtype=np.float32) / 255.0


class StereoSnippets(Dataset):
    """Snippets resized to ``height`` x ``width``, optionally augmented (flip + photometric)."""

    def __init__(self, sources: list[SnippetSource], height: int, width: int, augment: bool = False,
                 seed: int = 0, with_depth: bool = False) -> None:
        if not sources:
            raise BadInputError("no training snippets found (check the data folder and split)")
        self.sources = sources
        self.height, self.width = int(height), int(width)
        self.augment = augment
        self.seed = int(seed)
        self.with_depth = with_depth
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        """Augmentation draws depend on (seed, epoch, index)."""
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.sources)

    def camera_at_training_size(self, index: int = 0) -> Camera:
        """The camera of snippet ``index`` scaled to the training size."""
        return self.sources[index].camera.scaled(self.width, self.height)

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        src = self.sources[index]
        left = np.stack([_to_tensor(read_rgb(p), self.height, self.width) for p in src.left])
        right = np.stack([_to_tensor(read_rgb(p), self.height, self.width) for p in src.right])
        cam = src.camera.scaled(self.width, self.height)
        K = cam.matrix.astype(np.float32)
        if self.augment:
            rng = np.random.default_rng([self.seed, self.epoch, index])
            left, right, K = augment_snippet(left, right, K, rng)
        sample = {"left": torch.from_numpy(left), "right": torch.from_numpy(right), "K": torch.from_numpy(K),
                  "baseline": torch.tensor(src.baseline_m, dtype=torch.float32), "index": torch.tensor(index)}
        if self.with_depth:
            sample["depth_gt"] = torch.from_numpy(self._gt_depth(src))
        return sample

    def _gt_depth(self, src: SnippetSource) -> np.ndarray:
        """Target frame ground-truth depth [h, w] metres at the original resolution (0 = none)."""
        if src.gt_depth is not None and src.gt_depth.is_file():
            from undemon.formats import read_depth_png

            return read_depth_png(src.gt_depth).astype(np.float32)
        return np.zeros((src.camera.height, src.camera.width), np.float32)
