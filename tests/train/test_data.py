"""The trainer's loader over the cache: each sample once per epoch, in an order fixed by
(seed, epoch) whatever the workers, split between ranks without overlap."""

from __future__ import annotations

from pathlib import Path

import torch

from golfer.data import CacheDataset
from golfer.experiment import TrainConfig
from golfer.train import EpochBatchSampler
from golfer.train.data import make_train_loader

CPU = torch.device("cpu")


def _ids(loader: torch.utils.data.DataLoader) -> list[tuple[str, int]]:  # type: ignore[type-arg]
    return [(sid, int(t)) for b in loader for sid, t in zip(b.scenario_ids, b.track_ids)]


def _loader(
    ds: CacheDataset, sampler: EpochBatchSampler, workers: int
) -> torch.utils.data.DataLoader:  # type: ignore[type-arg]
    return make_train_loader(ds, sampler, TrainConfig(num_workers=workers, seed=7), CPU)


def test_the_training_loader_with_workers(train_cache: Path) -> None:
    ds = CacheDataset(train_cache)
    n, bs = len(ds), 3
    everything = {(ds[i].scenario_id, ds[i].track_id) for i in range(n)}
    assert len(everything) == n
    sampler = EpochBatchSampler(n, bs, seed=7)
    loader = _loader(ds, sampler, workers=2)
    epoch0 = _ids(loader)
    # Each sample at most once; only the last incomplete batch is left out.
    assert len(epoch0) == len(set(epoch0)) == (n // bs) * bs and set(epoch0) <= everything
    assert _ids(loader) == epoch0  # same epoch, same order
    sampler.set_epoch(1)
    epoch1 = _ids(loader)
    assert epoch1 != epoch0 and len(set(epoch1)) == len(epoch1)
    inline = EpochBatchSampler(n, bs, seed=7)
    inline.set_epoch(1)
    assert _ids(_loader(ds, inline, workers=0)) == epoch1  # the workers change nothing
    ranks = [
        _ids(_loader(ds, EpochBatchSampler(n, 4, seed=7, rank=r, world_size=2), workers=0))
        for r in (0, 1)
    ]
    assert len(ranks[0]) == len(ranks[1]) == (n // 4) * 2 and not set(ranks[0]) & set(ranks[1])
    batch = next(iter(_loader(ds, EpochBatchSampler(n, 4, seed=7), workers=0)))
    assert batch.batch_size == 4 and batch.agent_tokens.dtype == torch.float32
