"""Stereo snippet datasets over the two KITTI layouts (PyTorch ``Dataset``).

A sample is one snippet of n consecutive frames in time order, target index c = (n - 1) // 2:
``left``, ``right``: [n, 3, H, W] float32 RGB in [0, 1] at the training size; ``K``: [3, 3] at the
training size; ``baseline``: [] metres; ``index``: the sample's index. Augmentation (docs/DESIGN.md
section 7) is seeded per (epoch seed, sample), so data order and augmentation replay exactly on
resume.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from undemon.camera import Camera
from undemon.data.augment import augment_snippet
from undemon.errors import BadInputError
from undemon.formats.image import read_image
from undemon.preprocess import resize, to_chw_unit, to_rgb8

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
    """An image file as RGB uint8 [H, W, 3] (``undemon.formats.image.read_image``, the runtime's
    reader; gray replicated, 16-bit rescaled); BadInputError naming the file if unreadable."""
    return to_rgb8(read_image(path))


class StereoSnippets(Dataset):
    """Snippets resized to ``height`` x ``width``, optionally augmented (flip + photometric)."""

    def __init__(self, sources: list[SnippetSource], height: int, width: int, augment: bool = False,
                 seed: int = 0, with_depth: bool = False, cache_bytes: int = 0, wide_colours: bool = False,
                 sharpness: bool = False, flip_about: str = "centre", grey: float = 0.0) -> None:
        """``wide_colours``: the augmentation adds contrast and saturation to the paper's changes;
        ``sharpness``: it also blurs or sharpens; ``flip_about``: its flip mirrors about the image
        centre or the principal point; ``grey``: the share of snippets it turns grey
        (``undemon.data.augment``).
        ``cache_bytes``: keep decoded, resized frames (uint8) in memory when all of them fit in
        this many bytes (0: never). A snippet's frames recur in its neighbours' snippets and in
        every epoch; the cache decodes each file once, with the same values as decoding anew."""
        if not sources:
            raise BadInputError("no training snippets found (check the data folder and split)")
        self.sources = sources
        frames = {p for src in sources for p in (*src.left, *src.right)}
        self.cached = 0 < len(frames) * int(height) * int(width) * 3 <= cache_bytes
        self._cache: dict[Path, np.ndarray] = {}
        self.height, self.width = int(height), int(width)
        self.augment = augment
        self.wide_colours = wide_colours
        self.sharpness = sharpness
        self.flip_about = flip_about
        self.grey = float(grey)
        self.seed = int(seed)
        self.with_depth = with_depth
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        """Augmentation draws depend on (seed, epoch, index)."""
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.sources)

    def rig_at_training_size(self) -> tuple[Camera, float, int]:
        """(camera, baseline metres, number of distinct rigs) that describes the whole set.

        Every sample carries its own snippet's K and baseline into the loss; this is what a
        checkpoint records for the runtime: the median over the snippets of each intrinsic (at
        the training size) and of the baseline, so that one date's camera does not stand for
        all of KITTI's (fx 707-721 px at 1242 wide).
        """
        cams = [s.camera.scaled(self.width, self.height) for s in self.sources]
        rows = np.array([(c.fx, c.fy, c.cx, c.cy, s.baseline_m) for c, s in zip(cams, self.sources)])
        fx, fy, cx, cy, baseline = (float(v) for v in np.median(rows, axis=0))
        distinct = len({tuple(np.round(r, 6)) for r in rows})
        source = cams[0].source if distinct == 1 else f"median of {distinct} training rigs"
        return Camera(fx, fy, cx, cy, self.width, self.height, source), baseline, distinct

    def _frame(self, path: Path) -> np.ndarray:
        """float32 [3, H, W] in [0, 1] of one image at the training size (cached when enabled)."""
        if not self.cached:
            return to_chw_unit(read_rgb(path), self.height, self.width)
        small = self._cache.get(path)
        if small is None:
            small = self._cache[path] = resize(read_rgb(path), self.width, self.height)
        return to_chw_unit(small, self.height, self.width)

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        src = self.sources[index]
        left = np.stack([self._frame(p) for p in src.left])
        right = np.stack([self._frame(p) for p in src.right])
        cam = src.camera.scaled(self.width, self.height)
        K = cam.matrix.astype(np.float32)
        if self.augment:
            rng = np.random.default_rng([self.seed, self.epoch, index])
            left, right, K = augment_snippet(left, right, K, rng, wide=self.wide_colours,
                                             sharpness=self.sharpness, flip_about=self.flip_about,
                                             grey=self.grey)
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
