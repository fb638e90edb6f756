"""Accumulating, merging and saving dataset statistics."""

from __future__ import annotations

import json

import numpy as np
import pytest

from golfer.errors import DataError
from golfer.stats.histogram import DatasetStats
from golfer.stats.measure import scenario_samples

from .conftest import two_car_scenario


def test_merge_of_parts_equals_one_pass() -> None:
    samples = scenario_samples(two_car_scenario())
    whole, left, right = DatasetStats(), DatasetStats(), DatasetStats()
    for _ in range(3):
        whole.add_samples(samples)
    left.add_samples(samples)
    right.add_samples(samples)
    right.add_samples(samples)
    left.merge(right)
    assert left.scenarios == whole.scenarios == 3
    for name, h in whole.histograms.items():
        assert np.array_equal(h.counts, left.histograms[name].counts), name
        assert h.sum == pytest.approx(left.histograms[name].sum)
    speed = whole.histograms["speed_mps.vehicle"]
    assert speed.mean == pytest.approx(5.0) and speed.std == pytest.approx(5.0)


def test_json_round_trip() -> None:
    stats = DatasetStats()
    stats.add_samples(scenario_samples(two_car_scenario()))
    data = json.loads(json.dumps(stats.to_json()))
    back = DatasetStats.from_json(data)
    assert back.scenarios == 1
    for name, h in stats.histograms.items():
        assert np.array_equal(back.histograms[name].counts, h.counts), name
        if h.total:
            assert back.histograms[name].mean == pytest.approx(h.mean, nan_ok=True)
    del data["stats"]["lane_length_m"]
    with pytest.raises(DataError, match="lane_length_m"):
        DatasetStats.from_json(data)
