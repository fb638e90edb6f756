"""The training dataset of a run: the cache of ``train.train_cache``, checked against the config."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from torch.utils.data import Dataset

from golfer.errors import DataError
from golfer.experiment.config import ExperimentConfig


def open_train_dataset(config: ExperimentConfig) -> Dataset[Any]:
    """The cache dataset of ``config.train.train_cache``.

    Raises:
        DataError: no path set, no cache there, an empty cache, or a cache built with another
            feature config (the message names the fields that differ).
    """
    from golfer.config import describe_differences
    from golfer.data.cache import CacheMeta
    from golfer.data.config import preprocess_command
    from golfer.data.loader import CacheDataset

    raw = config.train.train_cache
    if not raw:
        raise DataError("train.train_cache is not set (a directory written by golfer preprocess)")
    path = Path(raw)
    if not path.exists():
        raise DataError(f"train.train_cache {path}: no cache there (run golfer preprocess first)")
    try:
        meta = CacheMeta.read(path)
        diffs = describe_differences(config.features, meta.feature_config)
        if diffs:
            raise DataError(
                f"{path}: the cache was built with other features than this run's (run != cache: "
                f"{'; '.join(diffs)}); rebuild it with the run's features, "
                f"`{preprocess_command(config.features, all_agents=meta.all_agents)}`, "
                "and pass train.train_cache=NEW_CACHE"
            )
        dataset = CacheDataset(path, config.features)
    except DataError as exc:
        raise DataError(f"train.train_cache: {exc}") from None
    if len(dataset) == 0:
        raise DataError(f"train.train_cache {path}: the cache holds no samples")
    return dataset
