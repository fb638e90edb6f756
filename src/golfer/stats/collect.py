"""Statistics of whole datasets: streamed record by record, split over worker processes.

Every worker reads every ``num_parts``-th record of all the dataset's files (the others are
skipped unparsed), so work splits evenly whatever the number and size of files, and the merged
histograms do not depend on the number of workers.
"""

from __future__ import annotations

import contextlib
import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from golfer.io.tfrecord import ReadStats, expand_paths
from golfer.stats.histogram import DatasetStats

PARTS_PER_WORKER = 4
"""Work is cut finer than the workers so progress moves and a slow part does not idle the rest."""


@dataclass(frozen=True)
class _Part:
    paths: tuple[Path, ...]
    index: int
    count: int
    skip_corrupt: bool
    per_scenario: bool = False


@dataclass(frozen=True)
class PartResult:
    """One part's histograms and how many records it skipped.

    Attributes:
        stats: the part's histograms, all its scenarios merged.
        skipped: records skipped (corrupt or not a Scenario).
        scenarios: with ``per_scenario``, ((file, record index), that scenario's statistics)
            for each of its scenarios; else empty.
    """

    stats: DatasetStats
    skipped: int
    scenarios: tuple[tuple[tuple[str, int], DatasetStats], ...] = ()


def dataset_paths(spec: str | Path | Sequence[str | Path]) -> list[Path]:
    """The files of one dataset: a file, directory or glob, or several of them joined by commas."""
    if isinstance(spec, str):
        items: list[str | Path] = [s for s in spec.split(",") if s]
    elif isinstance(spec, Path):
        items = [spec]
    else:
        items = list(spec)
    return expand_paths(items)


def _run_part(part: _Part) -> PartResult:
    from golfer.io import iter_scenario_records
    from golfer.stats.measure import scenario_samples

    stats = DatasetStats()
    read = ReadStats()
    each: list[tuple[tuple[str, int], DatasetStats]] = []
    for path, index, scenario in iter_scenario_records(
        list(part.paths),
        skip_corrupt=part.skip_corrupt,
        stats=read,
        shard_index=part.index,
        num_shards=part.count,
    ):
        samples = scenario_samples(scenario)
        stats.add_samples(samples)
        if part.per_scenario:
            one = DatasetStats()
            one.add_samples(samples)
            each.append(((str(path), index), one))
    return PartResult(stats, read.skipped, tuple(each))


def collect(
    paths: Sequence[Path],
    *,
    workers: int = 1,
    skip_corrupt: bool = False,
    on_part: Callable[[PartResult], None] | None = None,
    per_scenario: list[DatasetStats] | None = None,
) -> tuple[DatasetStats, int]:
    """Histograms of every statistic over the scenarios of ``paths``.

    Args:
        paths: TFRecord files of ``Scenario`` records (plain or GZIP).
        workers: processes (1: in this process). Counts are identical for any value (sums of
            raw values agree to rounding).
        skip_corrupt: skip corrupt and non-Scenario records instead of stopping.
        on_part: called as each part finishes (progress).
        per_scenario: if given, filled with every scenario's own statistics, in file and record
            order whatever ``workers`` is (for :func:`golfer.stats.floor.sample_distances`).

    Returns:
        (merged statistics, records skipped).

    Raises:
        RecordError: a bad record, naming file and record (unless ``skip_corrupt``).
    """
    count = 1 if workers == 1 else workers * PARTS_PER_WORKER
    keep = per_scenario is not None
    parts = [_Part(tuple(paths), i, count, skip_corrupt, keep) for i in range(count)]
    total, skipped = DatasetStats(), 0
    each: list[tuple[tuple[str, int], DatasetStats]] = []
    with contextlib.ExitStack() as stack:
        results: Iterator[PartResult]
        if workers == 1:
            results = map(_run_part, parts)
        else:
            # "spawn" keeps workers clean of whatever the parent holds (torch threads).
            pool = stack.enter_context(multiprocessing.get_context("spawn").Pool(workers))
            # imap keeps part order, so merging does not depend on which worker finishes first.
            results = pool.imap(_run_part, parts)
        for result in results:
            total.merge(result.stats)
            skipped += result.skipped
            each.extend(result.scenarios)
            if on_part is not None:
                on_part(result)
    if per_scenario is not None:
        order = {str(p): i for i, p in enumerate(paths)}
        each.sort(key=lambda item: (order.get(item[0][0], len(order)), item[0]))
        per_scenario.extend(one for _, one in each)
    return total, skipped
