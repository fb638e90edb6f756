"""The distance a small reference shows by chance alone: how far apart a dataset and a few of
its own scenarios are.

Measured against a reference of a few scenarios (``../shared/womd`` holds two), a distance is
part difference and part sampling: a handful of scenes holds a few targets and a few cyclist
tracks, so even a simulator that drew from the real world would not reach zero. Drawing many
samples of the reference's size from the simulated scenarios themselves and measuring each one
against all of them gives that part: a distance at or under the draws' upper quantile is one
the reference cannot tell from none, and a halving of a distance is only visible where half of
it lies above the draws' median.

Legend: S scenarios, D draws.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from golfer.errors import DataError
from golfer.stats.distance import distance
from golfer.stats.histogram import DatasetStats
from golfer.stats.spec import STATS


def merged(parts: Sequence[DatasetStats]) -> DatasetStats:
    """One dataset's statistics from the statistics of its parts (e.g. one per scenario)."""
    total = DatasetStats()
    for part in parts:
        total.merge(part)
    return total


def reference_sizes(reference: DatasetStats) -> dict[str, int]:
    """Per statistic, the scenarios of ``reference`` that gave it samples: the sample size
    :func:`sample_distances` takes for it (a map that may be cut gives no map statistics)."""
    return {name: h.scenarios for name, h in reference.histograms.items()}


def sample_distances(
    scenarios: Sequence[DatasetStats],
    sample_size: int | Mapping[str, int],
    draws: int,
    seed: int = 0,
) -> dict[str, np.ndarray]:
    """Distance of ``draws`` random samples of ``sample_size`` scenarios to all of them.

    Args:
        scenarios: (S,) the statistics of one scenario each, in a fixed order (the draws are a
            function of ``seed`` and that order).
        sample_size: scenarios in each sample, drawn without replacement (the reference's size);
            or per statistic name (the reference's scenarios that gave it samples, see
            :attr:`golfer.stats.histogram.Histogram.scenarios`; a name left out uses the
            largest). Each draw orders the scenarios at random and a statistic takes its first
            ``sample_size``.
        draws: samples drawn.
        seed: of the draws.

    Returns:
        Statistic name -> (D,) float64 distances from each sample to all ``scenarios``, as
        :func:`golfer.stats.distance.distance` measures them (NaN where the sample has no
        sample of that statistic, e.g. two scenes without a cyclist, or its size is 0).

    Raises:
        DataError: fewer scenarios than the largest sample size, or a size under 0 or no size
            and count of at least 1.
    """
    sizes = _sizes(sample_size)
    largest = max(sizes.values())
    if largest < 1 or draws < 1 or min(sizes.values()) < 0:
        raise DataError(f"sample size {largest} and draws {draws} must be at least 1")
    if len(scenarios) < largest:
        raise DataError(f"{len(scenarios)} scenarios, fewer than the sample size {largest}")
    total = merged(scenarios)
    rng = np.random.default_rng(seed)
    out = {spec.name: np.full(draws, np.nan) for spec in STATS}
    for d in range(draws):
        picked = rng.choice(len(scenarios), size=largest, replace=False)
        prefix = [DatasetStats()]
        for i in picked:
            prefix.append(merged([prefix[-1], scenarios[i]]))
        for spec in STATS:
            k = sizes[spec.name]
            if k:
                out[spec.name][d] = distance(
                    spec, prefix[k].histograms[spec.name], total.histograms[spec.name]
                )
    return out


def _sizes(sample_size: int | Mapping[str, int]) -> dict[str, int]:
    if isinstance(sample_size, int):
        return {spec.name: sample_size for spec in STATS}
    largest = max(sample_size.values(), default=0)
    return {spec.name: int(sample_size.get(spec.name, largest)) for spec in STATS}


def floor_quantiles(
    samples: dict[str, np.ndarray], quantiles: Sequence[float] = (0.5, 0.9)
) -> dict[str, list[float | None]]:
    """Per statistic, the ``quantiles`` of :func:`sample_distances` over the draws that had
    samples (None where none had)."""
    out: dict[str, list[float | None]] = {}
    for name, values in samples.items():
        finite = values[np.isfinite(values)]
        out[name] = (
            [float(q) for q in np.quantile(finite, quantiles)]
            if len(finite)
            else [None] * len(quantiles)
        )
    return out
