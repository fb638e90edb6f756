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


def test_stationary_subset_keeps_the_movers_and_a_share_of_the_rest() -> None:
    import numpy as np

    from golfer.train.data import stationary_subset

    # 10 samples: indices 0-5 stationary (< 0.5 m), 6-9 moving.
    disp = np.array([0.0, 0.1, 0.2, 0.3, 0.49, 0.0, 0.5, 3.0, 10.0, 40.0])
    half = stationary_subset(disp, TrainConfig(stationary_keep_fraction=0.5, seed=3))
    assert set(half.tolist()) >= {6, 7, 8, 9}
    assert len(half) == 4 + 3 and list(half) == sorted(half)
    assert list(stationary_subset(disp, TrainConfig(stationary_keep_fraction=0.5, seed=3))) == list(
        half
    )
    assert list(stationary_subset(disp, TrainConfig(stationary_keep_fraction=0.0))) == [6, 7, 8, 9]
    assert len(stationary_subset(disp, TrainConfig(stationary_keep_fraction=1.0))) == 10
    wide = TrainConfig(stationary_keep_fraction=0.0, stationary_radius_m=5.0)
    assert list(stationary_subset(disp, wide)) == [8, 9]


def test_the_cache_future_displacement(train_cache: Path) -> None:
    import numpy as np

    ds = CacheDataset(train_cache)
    disp = ds.future_displacement_m()
    assert disp.shape == (len(ds),)
    for i in (0, len(ds) // 2, len(ds) - 1):
        s = ds[i]
        valid = np.flatnonzero(s.future_mask)
        expect = float(np.linalg.norm(s.future_xy[valid[-1]])) if len(valid) else 0.0
        assert abs(float(disp[i]) - expect) < 1e-3


def test_type_balance_repeats_the_rare_types() -> None:
    import numpy as np

    from golfer.train.data import type_balanced

    # 8 vehicles (1), 2 pedestrians (2), 1 cyclist (3), at indices 10..20.
    types = np.array([1] * 8 + [2] * 2 + [3])
    indices = np.arange(10, 21)
    assert list(type_balanced(indices, types, TrainConfig(type_balance=0.0))) == list(indices)
    equal = type_balanced(indices, types, TrainConfig(type_balance=1.0))
    counts = {k: int(np.isin(equal, indices[types == k]).sum()) for k in (1, 2, 3)}
    assert counts == {1: 8, 2: 8, 3: 8}
    assert list(equal) == sorted(equal) and set(equal) == set(indices)
    # a = 0.5: n_max^0.5 * n_t^0.5 = sqrt(8 * 2) = 4 pedestrians, sqrt(8) = 2.83 -> 3 cyclists.
    half = type_balanced(indices, types, TrainConfig(type_balance=0.5, seed=1))
    assert list(np.bincount(half)[10:]) == [1] * 8 + [2, 2, 3]
    again = type_balanced(indices, types, TrainConfig(type_balance=0.5, seed=1))
    assert list(again) == list(half)


def test_the_cache_object_types(train_cache: Path) -> None:
    ds = CacheDataset(train_cache)
    types = ds.object_types()
    assert types.shape == (len(ds),)
    assert [int(types[i]) for i in (0, len(ds) - 1)] == [ds[0].object_type, ds[-1].object_type]
