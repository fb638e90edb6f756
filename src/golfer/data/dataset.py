"""The torch dataset over a preprocessed cache: the samples training reads.

The batch order and the DataLoader are the trainer's (:class:`golfer.train.EpochBatchSampler`,
:func:`golfer.train.data.make_train_loader`); scenario files are featurised on the fly, in the
calling process, by :mod:`golfer.data.online` (validation and prediction).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from torch.utils.data import Dataset

from golfer.data.cache import CacheMeta, ShardReader, finished_shards
from golfer.data.config import FeatureConfig
from golfer.data.sample import Sample
from golfer.errors import DataError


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

    def future_displacement_m(self) -> np.ndarray:
        """(N,) float32 distance of every sample's last valid future state from its current
        position (the agent frame's origin), m; 0 without a valid future state. Reads only the
        future arrays, so it is cheap on a large cache."""
        out = []
        for d in self.shard_dirs:
            reader = ShardReader(d, self.config.points_per_polyline)
            xy = np.asarray(reader.array("future_xy"), np.float32)  # (n, 80, 2)
            mask = np.asarray(reader.array("future_mask"))  # (n, 80)
            last = mask.shape[1] - 1 - np.argmax(mask[:, ::-1], axis=1)
            end = xy[np.arange(len(xy)), last] * mask.any(axis=1, keepdims=True)
            out.append(np.linalg.norm(end, axis=1))
        return np.concatenate(out).astype(np.float32)

    def object_types(self) -> np.ndarray:
        """(N,) int8 object type of every sample's target (:class:`~golfer.constants.ObjectType`
        values). Reads one small array per shard."""
        out = [
            np.asarray(ShardReader(d, self.config.points_per_polyline).array("object_type"))
            for d in self.shard_dirs
        ]
        return np.concatenate(out).astype(np.int8)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_readers"] = {}
        return state
