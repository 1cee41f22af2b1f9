"""A resumable, distributed sampler: a seeded permutation per epoch, split across ranks.

Sample order depends only on (seed, epoch), so a run resumed at step k sees exactly the batches an
uninterrupted run would have seen from step k on.
"""

from __future__ import annotations

from collections.abc import Iterator

import torch
from torch.utils.data import Sampler

__all__ = ["ResumableDistributedSampler"]


class ResumableDistributedSampler(Sampler[int]):
    """Indices of one epoch for one rank, starting ``start`` samples into the rank's share.

    Each epoch's permutation is truncated to a multiple of ``world_size * batch_size`` so that every
    rank runs the same number of full batches.
    """

    def __init__(self, length: int, batch_size: int, seed: int = 0, rank: int = 0, world_size: int = 1) -> None:
        self.length, self.batch_size = int(length), int(batch_size)
        self.seed, self.rank, self.world_size = int(seed), int(rank), int(world_size)
        self.epoch = 0
        self.start = 0

    @property
    def batches_per_epoch(self) -> int:
        return max(1, self.length // (self.batch_size * self.world_size))

    def set_position(self, epoch: int, start_batch: int) -> None:
        self.epoch = int(epoch)
        self.start = int(start_batch) * self.batch_size

    def epoch_indices(self, epoch: int) -> list[int]:
        generator = torch.Generator().manual_seed(self.seed * 100_003 + epoch)
        perm = torch.randperm(self.length, generator=generator).tolist()
        need = self.batches_per_epoch * self.batch_size * self.world_size
        while len(perm) < need:  # tiny datasets: repeat
            perm += perm
        return perm[:need][self.rank::self.world_size]

    def __iter__(self) -> Iterator[int]:
        return iter(self.epoch_indices(self.epoch)[self.start:])

    def __len__(self) -> int:
        return self.batches_per_epoch * self.batch_size - self.start
