"""The chance distance of small samples: per-scenario statistics and the draws over them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from golfer.errors import DataError
from golfer.stats import STATS_BY_NAME, DatasetStats, collect, dataset_paths
from golfer.stats.floor import floor_quantiles, merged, sample_distances


def _tracks(count: float) -> DatasetStats:
    one = DatasetStats()
    one.add_samples({"tracks_per_scenario": np.array([count])})
    return one


def test_per_scenario_statistics_of_the_real_files_in_file_order(
    one_scenario_path: Path, scenario_input_path: Path
) -> None:
    paths = dataset_paths(f"{one_scenario_path},{scenario_input_path}")
    for workers in (1, 2):
        each: list[DatasetStats] = []
        total, _ = collect(paths, workers=workers, per_scenario=each)
        # README facts: 83 tracks in the first file, 257 in the second.
        assert [s.histograms["tracks_per_scenario"].sum for s in each] == [83, 257]
        for name, hist in merged(each).histograms.items():
            assert np.array_equal(hist.counts, total.histograms[name].counts), name


def test_one_of_two_scenarios_is_half_their_spread_away() -> None:
    spec = STATS_BY_NAME["tracks_per_scenario"]
    low, high = spec.centres[spec.bin_counts(np.array([10.0, 30.0])).nonzero()[0]]
    got = sample_distances([_tracks(10), _tracks(30)], sample_size=1, draws=20, seed=3)
    # Either sample is a point mass; all of them is half at each: W1 = half the gap.
    assert np.allclose(got["tracks_per_scenario"], (high - low) / 2)
    # Statistics no scenario has a sample of give NaN, and no quantile.
    assert np.isnan(got["speed_mps.vehicle"]).all()
    quantiles = floor_quantiles(got)
    assert quantiles["speed_mps.vehicle"] == [None, None]
    assert quantiles["tracks_per_scenario"] == pytest.approx([(high - low) / 2] * 2)


def test_a_sample_of_all_or_of_equals_is_no_distance() -> None:
    same = [_tracks(40) for _ in range(5)]
    assert np.all(sample_distances(same, 2, 10)["tracks_per_scenario"] == 0)
    mixed = [_tracks(n) for n in (5, 40, 90)]
    assert np.all(sample_distances(mixed, 3, 4)["tracks_per_scenario"] == 0)


def test_the_draws_depend_on_the_seed_only() -> None:
    mixed = [_tracks(n) for n in (5, 20, 40, 90, 150)]
    a = sample_distances(mixed, 2, 50, seed=1)["tracks_per_scenario"]
    assert np.array_equal(a, sample_distances(mixed, 2, 50, seed=1)["tracks_per_scenario"])
    assert not np.array_equal(a, sample_distances(mixed, 2, 50, seed=2)["tracks_per_scenario"])


def test_bad_sizes_are_errors() -> None:
    with pytest.raises(DataError, match="fewer than the sample size 3"):
        sample_distances([_tracks(1), _tracks(2)], 3, 5)
    with pytest.raises(DataError, match="at least 1"):
        sample_distances([_tracks(1)], 1, 0)


def test_each_statistic_draws_as_many_scenarios_as_the_reference_measured() -> None:
    spec = STATS_BY_NAME["tracks_per_scenario"]
    low, high = spec.centres[spec.bin_counts(np.array([10.0, 30.0])).nonzero()[0]]
    two = [_tracks(10), _tracks(30)]
    got = sample_distances(two, {"tracks_per_scenario": 1, "speed_mps.vehicle": 0}, draws=5)
    assert np.allclose(got["tracks_per_scenario"], (high - low) / 2)  # one of the two
    assert np.isnan(got["speed_mps.vehicle"]).all()  # size 0: the reference has none
    assert np.all(sample_distances(two, {"tracks_per_scenario": 2}, 3)["tracks_per_scenario"] == 0)


def test_histograms_count_the_scenarios_that_gave_samples(
    one_scenario_path: Path, one_example_path: Path
) -> None:
    stats, _ = collect([one_scenario_path, one_example_path])
    assert stats.scenarios == 2
    # The tf.Example's map may be cut: the map statistics stand on the Scenario file alone.
    assert stats.histograms["map_features_per_scenario.lane"].scenarios == 1
    assert stats.histograms["speed_mps.vehicle"].scenarios == 2
    back = DatasetStats.from_json(stats.to_json())
    assert back.histograms["map_features_per_scenario.lane"].scenarios == 1
