from __future__ import annotations

import pytest

from golfer.errors import ConfigError
from golfer.train import EpochBatchSampler


def test_each_sample_at_most_once_per_epoch_and_order_by_seed_and_epoch() -> None:
    s = EpochBatchSampler(23, 4, seed=3)
    s.set_epoch(0)
    epoch0 = list(s)
    assert len(epoch0) == 5 == s.batches_per_epoch
    flat = [i for b in epoch0 for i in b]
    assert len(set(flat)) == 20 and all(0 <= i < 23 for i in flat)
    s.set_epoch(1)
    assert list(s) != epoch0
    again = EpochBatchSampler(23, 4, seed=3)
    again.set_epoch(0)
    assert list(again) == epoch0


def test_start_batch_resumes_mid_epoch() -> None:
    s = EpochBatchSampler(40, 8, seed=1)
    s.set_epoch(2)
    full = list(s)
    s.set_epoch(2, start_batch=3)
    assert list(s) == full[3:]
    assert len(s) == 2


def test_ranks_split_each_global_batch() -> None:
    single = EpochBatchSampler(40, 8, seed=5)
    single.set_epoch(0)
    ranks = []
    for r in range(2):
        s = EpochBatchSampler(40, 8, seed=5, rank=r, world_size=2)
        s.set_epoch(0)
        ranks.append(list(s))
    for glob, b0, b1 in zip(list(single), *ranks):
        assert sorted(b0 + b1) == sorted(glob)
        assert len(b0) == len(b1) == 4


def test_bad_sizes() -> None:
    with pytest.raises(ConfigError, match="divisible"):
        EpochBatchSampler(40, 7, world_size=2)
    with pytest.raises(ConfigError, match="larger than"):
        EpochBatchSampler(5, 8)
