"""Statistics of the real WOMD files, streamed in one process and over two."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from golfer.stats import collect, dataset_paths


def test_real_files_match_their_facts(one_scenario_path: Path, scenario_input_path: Path) -> None:
    paths = dataset_paths(f"{one_scenario_path},{scenario_input_path}")
    assert paths == [one_scenario_path, scenario_input_path]
    one, skipped = collect(paths, workers=1)
    assert skipped == 0 and one.scenarios == 2
    h = one.histograms
    # README facts: 83 tracks (70 vehicles, 10 pedestrians, 3 cyclists) and 257 (189, 68, 0).
    assert h["tracks_per_scenario"].sum == 83 + 257
    assert h["tracks_per_scenario.vehicle"].sum == 70 + 189
    assert h["tracks_per_scenario.pedestrian"].sum == 10 + 68
    assert h["tracks_per_scenario.cyclist"].sum == 3
    assert h["targets_per_scenario"].sum == 3 + 4
    assert h["target_trajectory_type"].total == 7
    assert h["objects_of_interest"].sum == 0 + 2
    # 301 and 215 map features: 199 + 114 lanes, 8 + 4 stop signs, 3 + 6 speed bumps.
    kinds = h["map_feature_kind"].counts
    assert kinds.sum() == 301 + 215 and kinds[0] == 199 + 114 and kinds[3] == 12 and kinds[5] == 9
    # 91 dynamic states of 12 lane states, and 91 of none.
    assert h["signal_state"].total == 91 * 12
    # motion_data_one_scenario: 83 tracks x 91 states, 2957 invalid.
    assert h["valid_fraction"].total == 83 + 257

    two, _ = collect(paths, workers=2)
    assert two.scenarios == 2
    for name, hist in one.histograms.items():
        assert np.array_equal(hist.counts, two.histograms[name].counts), name
