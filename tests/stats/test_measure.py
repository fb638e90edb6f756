"""Samples of hand-made scenarios, checked against values worked out by hand."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from golfer.io import read_scenarios
from golfer.scenario import MAP_MAY_BE_CUT
from golfer.stats.measure import scenario_samples, time_to_collision, validity_patterns
from golfer.stats.spec import STATS_BY_NAME, TRAJECTORY_TYPES, VALIDITY_PATTERNS

from .conftest import two_car_scenario


def test_validity_patterns_and_gaps() -> None:
    valid = np.array(
        [
            [1, 1, 1, 1, 1, 1],  # full
            [0, 0, 1, 1, 1, 1],  # enters
            [1, 1, 1, 0, 0, 0],  # leaves
            [0, 1, 1, 1, 0, 0],  # enters and leaves
            [1, 0, 1, 0, 0, 1],  # two gaps
            [0, 0, 0, 0, 0, 0],  # never
        ],
        dtype=bool,
    )
    pattern, gaps = validity_patterns(valid)
    assert [VALIDITY_PATTERNS[p] for p in pattern] == list(VALIDITY_PATTERNS)
    assert gaps.tolist() == [0, 0, 0, 0, 2, 0]


def test_time_to_collision_head_on_and_apart() -> None:
    xy = np.array([[0.0, 0.0], [20.0, 0.0], [0.0, 100.0]])
    velocity = np.array([[5.0, 0.0], [-5.0, 0.0], [0.0, 10.0]])
    radius = np.array([1.0, 1.0, 1.0])
    # 0 and 1 close at 10 m/s from 20 m apart, discs touch at 2 m: 1.8 s. 2 runs away.
    ttc = time_to_collision(xy, velocity, radius, np.array([0, 2]))
    assert ttc[0] == pytest.approx(1.8)
    assert ttc[1] == np.inf
    touching = time_to_collision(
        np.array([[0.0, 0.0], [1.0, 0.0]]), np.zeros((2, 2)), radius[:2], np.array([0])
    )
    assert touching[0] == 0.0


def test_samples_of_two_car_scenario() -> None:
    s = scenario_samples(two_car_scenario())
    assert set(s) == set(STATS_BY_NAME)
    assert s["tracks_per_scenario"].tolist() == [3]
    assert s["tracks_per_scenario.vehicle"].tolist() == [2]
    assert s["tracks_per_scenario.pedestrian"].tolist() == [1]
    assert s["valid_fraction"] == pytest.approx([1.0, 1.0, 21 / 91])
    assert [VALIDITY_PATTERNS[p] for p in s["validity_pattern"]] == [
        "full",
        "full",
        "enters_and_leaves",
    ]
    # Car 0 at 10 m/s for 91 steps, car 1 at rest: constant speeds, no acceleration.
    assert np.sort(s["speed_mps.vehicle"]).tolist() == [0.0] * 91 + [10.0] * 91
    assert len(s["accel_mps2.vehicle"]) == 2 * 90 and not s["accel_mps2.vehicle"].any()
    assert len(s["jerk_mps3.vehicle"]) == 2 * 89
    # Yaw rate only while moving: car 0's 90 step pairs.
    assert len(s["yaw_rate_radps.vehicle"]) == 90
    assert TRAJECTORY_TYPES[int(s["target_trajectory_type"][0])] == "straight"
    # At the current step car 0 is at (0, 0), car 1 at (30, 0); the pedestrian is not valid yet.
    assert s["target_nn_distance_m"].tolist() == [30.0]
    # Discs of radius (4 + 2) / 4 = 1.5 m each touch at 3 m: (30 - 3) / 10 = 2.7 s.
    assert s["target_ttc_s"] == pytest.approx([2.7])
    assert s["map_feature_kind"].tolist() == [0, 3]
    assert s["lane_length_m"] == pytest.approx([14.0])
    assert s["map_features_per_scenario.lane"].tolist() == [1]
    # 4 points in a 6 m x 8 m box: 4 / 48e-6 km2.
    assert s["map_points_per_km2"] == pytest.approx([4 / 48e-6])
    assert s["signal_lanes_per_step"].tolist() == [1] * 91
    assert set(s["signal_state"].tolist()) == {6}


def test_a_map_that_may_be_cut_gives_no_map_samples(one_example_path: Path) -> None:
    (scenario,) = list(read_scenarios(one_example_path))
    assert scenario.metadata[MAP_MAY_BE_CUT] == "true"
    samples = scenario_samples(scenario)
    assert not any(name.startswith(("map_", "lane_")) for name in samples)
    assert len(samples["target_trajectory_type"]) == 8  # the rest is measured
    whole = dataclasses.replace(scenario, metadata={})
    assert scenario_samples(whole)["map_features_per_scenario.lane"].tolist() == [131]
