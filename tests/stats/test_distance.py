"""Distances between histograms: hand-computable cases."""

from __future__ import annotations

import numpy as np
import pytest

from golfer.stats.distance import distance
from golfer.stats.histogram import Histogram
from golfer.stats.spec import STATS_BY_NAME, StatKind, StatSpec


def _hist(spec: StatSpec, values: list[float]) -> Histogram:
    h = Histogram(np.zeros(spec.num_bins, np.int64))
    h.add(spec.bin_counts(np.array(values)), np.array(values), spec.kind is StatKind.CONTINUOUS)
    return h


def test_wasserstein_of_shifted_mass_is_the_shift() -> None:
    spec = STATS_BY_NAME["speed_mps.vehicle"]  # 0.5 m/s bins
    a = _hist(spec, [1.1, 2.1, 3.1])
    b = _hist(spec, [3.1, 4.1, 5.1])
    assert distance(spec, a, b) == pytest.approx(2.0)
    assert distance(spec, a, a) == 0.0


def test_values_out_of_range_count_in_end_bins() -> None:
    spec = STATS_BY_NAME["speed_mps.vehicle"]
    counts = spec.bin_counts(np.array([-3.0, 0.0, 39.99, 40.0, 500.0]))
    assert counts[0] == 2 and counts[-1] == 3 and counts.sum() == 5


def test_jensen_shannon_same_and_disjoint() -> None:
    spec = STATS_BY_NAME["target_trajectory_type"]
    a = _hist(spec, [0, 1, 1])
    assert distance(spec, a, a) == 0.0
    assert distance(spec, a, _hist(spec, [5, 7])) == pytest.approx(1.0)


def test_empty_side_gives_nan() -> None:
    spec = STATS_BY_NAME["target_ttc_s"]
    assert np.isnan(distance(spec, _hist(spec, []), _hist(spec, [1.0])))
