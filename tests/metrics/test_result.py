"""Leaderboard summary, tables, JSON, and the config presets."""

from __future__ import annotations

import json

import numpy as np
import pytest

from golfer.config import from_dict, to_dict
from golfer.errors import ConfigError
from golfer.metrics import (
    CHALLENGE_CONFIG,
    LeaderboardSummary,
    MetricsConfig,
    MotionMetricsResult,
    StepConfig,
    metrics_config_preset,
)


def make_result(values: dict[str, list[float]]) -> MotionMetricsResult:
    names = CHALLENGE_CONFIG.breakdown_names()
    arrays = {k: np.array(v, np.float32) for k, v in values.items()}
    return MotionMetricsResult(
        **arrays,
        breakdown_names=names,
        type_names=("VEHICLE", "PEDESTRIAN", "CYCLIST"),
        time_names=("3s", "5s", "8s"),
    )


@pytest.fixture
def result() -> MotionMetricsResult:
    base = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, -1, -1, -1]  # no cyclist
    return make_result(
        {
            "min_ade": base,
            "min_fde": [2 * v if v != -1 else -1 for v in base],
            "miss_rate": base,
            "overlap_rate": base,
            "mean_average_precision": base,
            "soft_mean_average_precision": [0.3, 0.3, 0.3, 0.6, 0.6, 0.0, -1, -1, -1],
        }
    )


def test_summary_averages_present_breakdowns_only(result: MotionMetricsResult) -> None:
    s = result.summary
    assert s.soft_map == pytest.approx(0.35)  # mean of the six present entries
    assert s.min_ade == pytest.approx(0.35)
    assert s.min_fde == pytest.approx(0.7)
    assert s.by_type["CYCLIST"]["soft_map"] == -1.0
    assert s.by_type["PEDESTRIAN"]["soft_map"] == pytest.approx(0.4)
    assert s.by_time["8s"]["min_ade"] == pytest.approx(0.45)


def test_summary_of_nothing_is_minus_one() -> None:
    r = make_result(
        {
            k: [-1.0] * 9
            for k in (
                "min_ade",
                "min_fde",
                "miss_rate",
                "overlap_rate",
                "mean_average_precision",
                "soft_mean_average_precision",
            )
        }
    )
    assert r.summary.soft_map == -1.0


def test_json_and_tables(result: MotionMetricsResult) -> None:
    d = json.loads(json.dumps(result.to_dict()))
    assert d["breakdown_names"][0] == "TYPE_VEHICLE_5"
    assert d["summary"]["soft_map"] == pytest.approx(0.35)
    assert set(d["summary"]) >= {
        "soft_map",
        "map",
        "min_ade",
        "min_fde",
        "miss_rate",
        "overlap_rate",
    }
    table = result.format_table()
    assert "TYPE_PEDESTRIAN_15" in table and "Average" in table
    lines = table.splitlines()
    assert len({len(line) for line in lines if line.strip()}) <= 2  # aligned columns
    assert "-" in lines[-2]
    summary_table = result.summary.format_table()
    assert summary_table.splitlines()[0].split()[:2] == ["Soft", "mAP"]
    assert "CYCLIST" in summary_table and "8s" in summary_table
    assert isinstance(result.summary, LeaderboardSummary)


def test_result_checks_shapes() -> None:
    with pytest.raises(ValueError, match="min_ade"):
        make_result(
            {
                "min_ade": [0.0],
                **{
                    k: [0.0] * 9
                    for k in (
                        "min_fde",
                        "miss_rate",
                        "overlap_rate",
                        "mean_average_precision",
                        "soft_mean_average_precision",
                    )
                },
            }
        )


def test_presets_and_config_round_trip() -> None:
    assert metrics_config_preset("challenge") is CHALLENGE_CONFIG
    assert metrics_config_preset("challenge_2022").trajectory_classifier == "2022"
    with pytest.raises(ConfigError, match="unknown metrics preset"):
        metrics_config_preset("nope")
    assert from_dict(MetricsConfig, to_dict(CHALLENGE_CONFIG)) == CHALLENGE_CONFIG
    c = CHALLENGE_CONFIG
    assert c.num_prediction_steps == 16 and c.num_track_steps == 91
    np.testing.assert_array_equal(c.prediction_track_steps(), np.arange(15, 91, 5))
    lat, _ = c.thresholds_float32()
    assert lat[1] == float(np.float32(1.8)) != 1.8
    assert c.breakdown_names()[-1] == "TYPE_CYCLIST_15"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"prediction_steps_per_second": 3}, "must divide"),
        ({"step_configurations": ()}, "at least one"),
        ({"step_configurations": (StepConfig(16, 1.0, 2.0),)}, "must be < 16"),
        ({"step_configurations": (StepConfig(5, 1.0, 2.0), StepConfig(5, 1.0, 2.0))}, "repeat"),
        ({"max_predictions": 0}, "max_predictions"),
        ({"speed_lower_bound": 20.0}, "speed_lower_bound"),
    ],
)
def test_bad_configs(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        MetricsConfig(**kwargs)  # type: ignore[arg-type]


def test_other_config_changes_the_breakdowns() -> None:
    from golfer.metrics import MotionMetricsAccumulator

    config = MetricsConfig(
        step_configurations=(StepConfig(3, 0.5, 1.0), StepConfig(15, 3.0, 6.0)), max_predictions=3
    )
    r = MotionMetricsAccumulator(config).result()
    assert r.breakdown_names == (
        "TYPE_VEHICLE_3",
        "TYPE_VEHICLE_15",
        "TYPE_PEDESTRIAN_3",
        "TYPE_PEDESTRIAN_15",
        "TYPE_CYCLIST_3",
        "TYPE_CYCLIST_15",
    )
    assert r.time_names == ("2s", "8s")
