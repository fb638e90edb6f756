"""Constant-velocity baseline: hand-computable rollouts on a hand-made scenario."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from golfer.errors import ConfigError, DataError
from golfer.predict.baseline import (
    ConstantVelocityConfig,
    constant_velocity,
    constant_velocity_scenario,
)
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals


def make_scenario(scenario_id: str = "s0", num_steps: int = 91) -> Scenario:
    """Two tracks: track 7 at (10, 5) moving +y at 2 m/s, track 9 valid only up to step 8."""
    a = 2
    z = np.zeros((a, num_steps))
    f32 = np.zeros((a, num_steps), np.float32)
    t = np.arange(num_steps) * 0.1
    x = np.stack([np.full(num_steps, 10.0), 100.0 + 3.0 * t])
    y = np.stack([5.0 + 2.0 * (t - 1.0), np.zeros(num_steps)])
    vx = np.stack([np.zeros(num_steps), np.full(num_steps, 3.0)]).astype(np.float32)
    vy = np.stack([np.full(num_steps, 2.0), np.zeros(num_steps)]).astype(np.float32)
    valid = np.ones((a, num_steps), bool)
    valid[1, 9:] = False
    tracks = Tracks(
        ids=np.array([7, 9], np.int64),
        object_types=np.array([1, 3], np.int8),
        x=x,
        y=y,
        z=z,
        length=f32 + 4.0,
        width=f32 + 2.0,
        height=f32 + 1.5,
        heading=f32 + np.float32(np.pi / 2),
        velocity_x=vx,
        velocity_y=vy,
        valid=valid,
    )
    return Scenario(
        scenario_id=scenario_id,
        timestamps_seconds=t,
        current_time_index=10,
        sdc_track_index=0,
        tracks=tracks,
        tracks_to_predict=np.array([0, 1], np.int64),
        tracks_to_predict_difficulty=np.zeros(2, np.int8),
        objects_of_interest=np.zeros(0, np.int64),
        map=MapFeatures.empty(),
        signals=TrafficSignals.empty(num_steps),
    )


def test_single_mode_rolls_out_current_velocity() -> None:
    p = constant_velocity_scenario(make_scenario())
    assert p.num_modes == 1
    assert p.track_ids.tolist() == [7, 9]
    assert p.object_types.tolist() == [1, 3]
    np.testing.assert_allclose(p.scores, 1.0)
    # Track 7: 2 m/s along +y from (10, 5); step k after the current one is k * 0.1 s later.
    k = np.arange(1, 81) * 0.1
    np.testing.assert_allclose(p.trajectories_xy[0, 0, :, 0], 10.0, atol=1e-5)
    np.testing.assert_allclose(p.trajectories_xy[0, 0, :, 1], 5.0 + 2.0 * k, atol=1e-4)
    # Track 9 was last valid at step 8 (x = 102.4): 0.2 s more elapse before step 11.
    np.testing.assert_allclose(p.trajectories_xy[1, 0, :, 0], 102.4 + 3.0 * (k + 0.2), atol=1e-4)


def test_speed_scaled_modes_and_scores() -> None:
    config = ConstantVelocityConfig(speed_factors=(1.0, 0.5, 2.0, 0.0))
    p = constant_velocity_scenario(make_scenario(), config)
    assert p.num_modes == 4
    np.testing.assert_allclose(p.scores.sum(axis=1), 1.0, rtol=1e-6)
    assert np.argmax(p.scores[0]) == 0
    # exp(-|log f|): factors 0.5 and 2 score alike; 0 counts as 0.5.
    np.testing.assert_allclose(p.scores[0, 1], p.scores[0, 2])
    np.testing.assert_allclose(p.scores[0, 3], p.scores[0, 1])
    np.testing.assert_allclose(p.scores[0, 0] / p.scores[0, 1], 2.0, rtol=1e-6)
    np.testing.assert_allclose(p.trajectories_xy[0, 2, -1, 1], 5.0 + 2.0 * 2.0 * 8.0, atol=1e-3)
    np.testing.assert_allclose(p.trajectories_xy[0, 3, :, 1], 5.0, atol=1e-5)


def test_many_scenarios_and_errors() -> None:
    p = constant_velocity([make_scenario("a"), make_scenario("bbbb")])
    assert p.scenario_ids.tolist() == ["a", "a", "bbbb", "bbbb"]
    with pytest.raises(ConfigError):
        ConstantVelocityConfig(speed_factors=())
    with pytest.raises(ConfigError):
        ConstantVelocityConfig(speed_factors=(1.0, -1.0))
    empty = make_scenario()
    object.__setattr__(empty, "tracks_to_predict", np.zeros(0, np.int64))
    object.__setattr__(empty, "tracks_to_predict_difficulty", np.zeros(0, np.int8))
    with pytest.raises(DataError, match="no tracks_to_predict"):
        constant_velocity([empty])


def test_real_scenario_matches_the_official_constant_speed_rollout(
    one_scenario_path: Path, womd_dir: Path
) -> None:
    """The reference submission's first mode per object is a constant-speed rollout; for the
    pedestrian (heading along its velocity) our baseline gives the same official metrics."""
    import json

    from golfer.io import read_scenarios
    from golfer.metrics import evaluate_predictions

    scenarios = list(read_scenarios(one_scenario_path))
    result = evaluate_predictions(constant_velocity(scenarios), scenarios)
    official = json.loads((womd_dir / "example_submission.json").read_text())
    official = official["official_metrics_for_this_submission"]
    names = list(result.breakdown_names)
    for name in ("TYPE_PEDESTRIAN_5", "TYPE_PEDESTRIAN_9", "TYPE_PEDESTRIAN_15"):
        i = names.index(name)
        assert result.min_ade[i] == pytest.approx(official["min_ade"][i], abs=2e-3)
        assert result.miss_rate[i] == official["miss_rate"][i]
