"""Torch datasets over the cache and over scenario files, and the DataLoader factory.

Shuffling is deterministic: the order of an epoch depends only on ``seed`` and the epoch number
(set with ``loader.sampler.set_epoch(epoch)`` or :func:`set_epoch`), in one process and under
DDP alike (there :class:`torch.utils.data.DistributedSampler` splits each epoch's permutation
between ranks).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, DistributedSampler, IterableDataset, Sampler

from golfer.data.batch import Batch
from golfer.data.cache import CacheMeta, ShardReader, finished_shards
from golfer.data.collate import collate
from golfer.data.config import FeatureConfig
from golfer.data.features import build_samples
from golfer.data.sample import Sample
from golfer.errors import ConfigError, DataError


class CacheDataset(Dataset[Sample]):
    """The samples of a preprocessed cache, by index (memory-mapped, cheap at random).

    Args:
        cache_dir: made by :func:`golfer.data.preprocess` / ``golfer preprocess``.
        config: the feature configuration the caller expects; a cache built with another one
            is a :class:`DataError` naming the differing fields. ``None`` accepts the cache's.
        all_agents: likewise for the target selection, when given.

    Raises:
        DataError: not a cache, an incompatible one (other settings or format version), a
            damaged shard (named), or one without samples.
    """

    def __init__(
        self,
        cache_dir: str | Path,
        config: FeatureConfig | None = None,
        *,
        all_agents: bool | None = None,
    ) -> None:
        self.cache_dir = Path(cache_dir)
        if not self.cache_dir.is_dir():
            raise DataError(f"{self.cache_dir}: no such cache directory")
        self.meta = CacheMeta.read(self.cache_dir)
        if config is not None or all_agents is not None:
            wanted = CacheMeta(
                feature_config=config if config is not None else self.meta.feature_config,
                all_agents=self.meta.all_agents if all_agents is None else all_agents,
                split=self.meta.split,
            )
            wanted.check_compatible(self.meta, self.cache_dir)
        self.config = self.meta.feature_config
        self.shard_dirs = finished_shards(self.cache_dir)
        counts = [
            ShardReader(d, self.config.points_per_polyline).num_samples for d in self.shard_dirs
        ]
        self._ends = np.cumsum(counts, dtype=np.int64)
        if not self.shard_dirs or self._ends[-1] == 0:
            raise DataError(f"{self.cache_dir}: the cache holds no samples")
        self._readers: dict[int, ShardReader] = {}

    def __len__(self) -> int:
        return int(self._ends[-1])

    def __getitem__(self, index: int) -> Sample:
        n = len(self)
        if not -n <= index < n:
            raise IndexError(f"sample {index} outside [0, {n})")
        index %= n
        shard = int(np.searchsorted(self._ends, index, side="right"))
        reader = self._readers.get(shard)
        if reader is None:  # opened lazily, so that each worker process maps its own files
            reader = ShardReader(self.shard_dirs[shard], self.config.points_per_polyline)
            self._readers[shard] = reader
        start = int(self._ends[shard - 1]) if shard else 0
        return reader.sample(index - start)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_readers"] = {}
        return state


class ScenarioSampleDataset(IterableDataset[Sample]):
    """Samples built on the fly from scenario files (validation, inference, no cache).

    Records are split by a global index between DDP ranks and DataLoader workers, so each
    scenario is parsed by exactly one worker of one rank.
    """

    def __init__(
        self,
        paths: str | Path | Sequence[str | Path],
        config: FeatureConfig,
        *,
        all_agents: bool = False,
        skip_corrupt: bool = False,
        rank: int = 0,
        world_size: int = 1,
    ) -> None:
        from golfer.io import expand_paths

        self.paths = expand_paths(paths)
        self.config = config
        self.all_agents = all_agents
        self.skip_corrupt = skip_corrupt
        self.rank = rank
        self.world_size = world_size

    def __iter__(self) -> Iterator[Sample]:
        from golfer.io import current_shard, read_scenarios

        shard_index, num_shards = current_shard(self.rank, self.world_size)
        for scenario in read_scenarios(
            self.paths,
            skip_corrupt=self.skip_corrupt,
            shard_index=shard_index,
            num_shards=num_shards,
        ):
            yield from build_samples(scenario, self.config, all_agents=self.all_agents).samples


class EpochSampler(Sampler[int]):
    """Indices ``0..n-1``, shuffled by ``(seed, epoch)`` when ``shuffle``; see :meth:`set_epoch`."""

    def __init__(self, n: int, *, shuffle: bool, seed: int = 0) -> None:
        self.n = n
        self.shuffle = shuffle
        self.seed = seed
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return self.n

    def __iter__(self) -> Iterator[int]:
        if not self.shuffle:
            return iter(range(self.n))
        g = torch.Generator()
        g.manual_seed(self.seed + self.epoch)
        return iter(torch.randperm(self.n, generator=g).tolist())


def make_loader(
    dataset: Dataset[Sample],
    batch_size: int,
    *,
    shuffle: bool,
    seed: int = 0,
    num_workers: int = 0,
    distributed: bool = False,
    drop_last: bool = False,
    pin_memory: bool | None = None,
    num_replicas: int | None = None,
    rank: int | None = None,
    collate_fn: Callable[[list[Sample]], Batch] = collate,
    prefetch_factor: int | None = None,
) -> DataLoader[Sample]:
    """A DataLoader yielding :class:`Batch` es.

    Args:
        dataset: a map-style dataset of samples (e.g. :class:`CacheDataset`) or an iterable one
            (:class:`ScenarioSampleDataset`; no sampler, shuffle must be false).
        shuffle, seed: a fresh permutation per epoch from ``seed + epoch``.
        num_workers: worker processes (persistent between epochs).
        distributed: split each epoch between DDP ranks with a ``DistributedSampler``
            (``num_replicas``/``rank`` default to the initialised process group).
        pin_memory: default: when CUDA is available.
    """
    if batch_size < 1:
        raise ConfigError(f"batch_size must be >= 1, got {batch_size}")
    if num_workers < 0:
        raise ConfigError(f"num_workers must be >= 0, got {num_workers}")
    sampler: Sampler[int] | None
    if isinstance(dataset, IterableDataset):
        if shuffle:
            raise ConfigError("shuffle needs a map-style dataset (a cache), not scenario files")
        sampler = None
    elif distributed:
        sampler = DistributedSampler(
            dataset,
            num_replicas=num_replicas,
            rank=rank,
            shuffle=shuffle,
            seed=seed,
            drop_last=drop_last,
        )
    else:
        sampler = EpochSampler(len(dataset), shuffle=shuffle, seed=seed)  # type: ignore[arg-type]
    if pin_memory is None:
        pin_memory = torch.cuda.is_available()
    kwargs: dict[str, Any] = {}
    if num_workers > 0:
        kwargs["persistent_workers"] = True
        if prefetch_factor is not None:
            kwargs["prefetch_factor"] = prefetch_factor
    return DataLoader(
        dataset,
        batch_size=batch_size,
        sampler=sampler,
        num_workers=num_workers,
        collate_fn=collate_fn,
        pin_memory=pin_memory,
        drop_last=drop_last,
        **kwargs,
    )


def set_epoch(loader: DataLoader[Any], epoch: int) -> None:
    """Set the shuffling epoch of a loader made by :func:`make_loader` (no-op without sampler)."""
    sampler = loader.sampler
    if hasattr(sampler, "set_epoch"):
        sampler.set_epoch(epoch)
