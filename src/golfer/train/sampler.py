"""Deterministic, resumable batch order: a seeded permutation per epoch, shared out over ranks.

Global batch ``b`` of epoch ``e`` is ``perm(seed, e)[b * B:(b + 1) * B]`` and rank ``r`` of ``W``
takes its elements ``r::W``. So the samples of a step do not depend on the world size (a DDP run
sees the same global batches as one process), and a resumed run can start in the middle of an
epoch without reading the batches it skips.
"""

from __future__ import annotations

from collections.abc import Iterator

import torch
from torch.utils.data import Sampler

from golfer.errors import ConfigError


class EpochBatchSampler(Sampler[list[int]]):
    """Index batches of one rank for one epoch at a time (call :meth:`set_epoch` before iterating).

    Args:
        num_samples: size of the dataset.
        batch_size: global batch size B (over all ranks); must be divisible by ``world_size``.
        seed: the permutation of epoch e is drawn from a generator seeded with (seed, e).
        rank, world_size: this process in the DDP group.

    The last incomplete global batch of an epoch is dropped, so every step sees B samples.
    """

    def __init__(
        self,
        num_samples: int,
        batch_size: int,
        *,
        seed: int = 0,
        rank: int = 0,
        world_size: int = 1,
    ) -> None:
        if batch_size % world_size:
            raise ConfigError(
                f"train.batch_size: {batch_size} is not divisible by the world size {world_size}"
            )
        if num_samples < batch_size:
            raise ConfigError(
                f"train.batch_size: {batch_size} is larger than the {num_samples} training samples"
            )
        self.num_samples = num_samples
        self.batch_size = batch_size
        self.seed = seed
        self.rank = rank
        self.world_size = world_size
        self.epoch = 0
        self.start_batch = 0

    @property
    def batches_per_epoch(self) -> int:
        return self.num_samples // self.batch_size

    def set_epoch(self, epoch: int, start_batch: int = 0) -> None:
        """Iterate epoch ``epoch`` from its global batch ``start_batch`` on."""
        self.epoch = epoch
        self.start_batch = start_batch

    def permutation(self, epoch: int) -> torch.Tensor:
        g = torch.Generator().manual_seed(self.seed * 1_000_003 + epoch)
        return torch.randperm(self.num_samples, generator=g)

    def __len__(self) -> int:
        return self.batches_per_epoch - self.start_batch

    def __iter__(self) -> Iterator[list[int]]:
        perm = self.permutation(self.epoch)
        b = self.batch_size
        for i in range(self.start_batch, self.batches_per_epoch):
            yield perm[i * b : (i + 1) * b][self.rank :: self.world_size].tolist()
