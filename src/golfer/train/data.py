"""The training data of a run: the cache of ``train.train_cache``, checked against the config, and
the DataLoader that feeds it to the trainer in :class:`~golfer.train.sampler.EpochBatchSampler` order."""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, Subset

from golfer.data.collate import collate
from golfer.errors import DataError
from golfer.experiment.config import ExperimentConfig, TrainConfig
from golfer.train.sampler import EpochBatchSampler


def open_train_dataset(config: ExperimentConfig) -> Dataset[Any]:
    """The cache dataset of ``config.train.train_cache``.

    Raises:
        DataError: no path set, no cache there, an empty cache, or a cache built with another
            feature config (the message names the fields that differ).
    """
    from golfer.config import describe_differences
    from golfer.data.cache import CacheMeta
    from golfer.data.config import preprocess_command
    from golfer.data.dataset import CacheDataset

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
    train = config.train
    if train.stationary_keep_fraction == 1.0 and train.type_balance == 0.0:
        return dataset
    keep = np.arange(len(dataset))
    if train.stationary_keep_fraction < 1.0:
        keep = stationary_subset(dataset.future_displacement_m(), train)
    if train.type_balance > 0.0:
        keep = type_balanced(keep, dataset.object_types()[keep], train)
    return Subset(dataset, keep.tolist())


def stationary_subset(displacement_m: np.ndarray, config: TrainConfig) -> np.ndarray:
    """Indices (ascending) of the samples training keeps: every moving one, and a fixed share
    ``config.stationary_keep_fraction`` of the stationary ones (future displacement below
    ``config.stationary_radius_m``), drawn with a generator seeded by ``config.seed``.

    Args:
        displacement_m: (N,) future displacement of each sample, m.
    """
    stationary = np.flatnonzero(displacement_m < config.stationary_radius_m)
    rng = np.random.default_rng([config.seed, 0x57A7])
    kept = rng.permutation(stationary)[: round(config.stationary_keep_fraction * len(stationary))]
    drop = np.setdiff1d(stationary, kept)
    return np.setdiff1d(np.arange(len(displacement_m)), drop)


def type_balanced(indices: np.ndarray, object_types: np.ndarray, config: TrainConfig) -> np.ndarray:
    """``indices`` with each type's samples repeated to ``n_max^a * n_t^(1-a)`` entries
    (a = ``config.type_balance``, n_t the type's count, n_max the largest count): every sample
    ``floor`` times, and a seeded draw of them once more for the fraction left.

    Args:
        indices: (N,) sample indices.
        object_types: (N,) the type of each.

    Returns:
        (M,) ascending indices, M >= N; each type's count grows by at most ``n_max / n_t``.
    """
    kinds, counts = np.unique(object_types, return_counts=True)
    n_max = float(counts.max())
    rng = np.random.default_rng([config.seed, 0x7E5])
    parts = []
    for kind, n in zip(kinds, counts, strict=True):
        mine = indices[object_types == kind]
        wanted = round(n_max**config.type_balance * float(n) ** (1.0 - config.type_balance))
        whole, extra = divmod(wanted, int(n))
        parts += [np.tile(mine, whole), rng.permutation(mine)[:extra]]
    return np.sort(np.concatenate(parts))


def _ignore_sigint_in_worker(worker_id: int) -> None:
    """DataLoader workers leave Ctrl-C to the main process, which checkpoints before exiting."""
    del worker_id
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def make_train_loader(
    dataset: Dataset[Any], sampler: EpochBatchSampler, config: TrainConfig, device: torch.device
) -> DataLoader[Any]:
    """The trainer's DataLoader: ``sampler``'s index batches of ``dataset``, collated on workers.

    ``train.num_workers`` persistent workers (ignoring Ctrl-C, which the trainer handles),
    four batches prefetched each, pinned memory on CUDA.
    """
    workers = config.num_workers
    return DataLoader(
        dataset,
        batch_sampler=sampler,
        collate_fn=collate,
        num_workers=workers,
        pin_memory=device.type == "cuda",
        persistent_workers=workers > 0,
        prefetch_factor=4 if workers > 0 else None,
        worker_init_fn=_ignore_sigint_in_worker if workers > 0 else None,
        # Its own generator keeps iterator creation from consuming the global torch RNG.
        generator=torch.Generator().manual_seed(config.seed),
    )
