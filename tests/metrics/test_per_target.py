"""Per-target results: rows = evaluated targets, aggregates = evaluate's, hand-made values, CSV."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from golfer.constants import ObjectType
from golfer.errors import DataError
from golfer.metrics import TargetMetrics, evaluate_predictions
from golfer.predictions import Predictions
from golfer.scenario import Scenario
from tests.metrics.test_evaluate import batch_to_inputs, make_scenario

AGGREGATED = ("min_ade", "min_fde", "miss_rate", "overlap_rate")


def test_rows_and_aggregates_equal_evaluate(build: SimpleNamespace) -> None:
    batch = build.random_batch(11, b=9)
    preds, scenarios = batch_to_inputs(batch)
    result = evaluate_predictions(preds, scenarios, chunk_size=4, per_target=True)
    t = result.targets
    assert t is not None and t.num_targets == result.num_targets
    agg = t.aggregate()
    for name in AGGREGATED:
        np.testing.assert_allclose(agg[name], getattr(result, name), atol=1e-6, err_msg=name)
    assert evaluate_predictions(preds, scenarios).targets is None


def straight_scenario() -> tuple[Scenario, Predictions]:
    """One vehicle driving along x at 10 m/s; two modes: exact (p 0.25) and 2 m to the left."""
    t = 91
    gt = np.zeros((1, t, 7))
    gt[0, :, 0] = np.arange(t) * 1.0  # x, 10 m/s at 10 Hz
    gt[0, :, 2:4] = (4.0, 2.0)
    gt[0, :, 5] = 10.0
    sc = make_scenario("s", gt, np.ones((1, t), bool), np.array([1]), np.array([7]), np.array([0]))
    fut = np.stack([np.arange(11, t) * 1.0, np.zeros(80)], -1)
    traj = np.stack([fut, fut + np.array([0.0, 2.0])])[None].astype(np.float32)  # (1, 2, 80, 2)
    preds = Predictions(
        scenario_ids=np.array(["s"]),
        track_ids=np.array([7], np.int64),
        object_types=np.array([1], np.int8),
        trajectories_xy=traj,
        scores=np.array([[1.0, 3.0]], np.float32),  # normalised: 0.25, 0.75
    )
    return sc, preds


def test_hand_computed_row() -> None:
    sc, preds = straight_scenario()
    t = evaluate_predictions(preds, [sc], per_target=True).targets
    assert t is not None and t.num_targets == 1
    assert t.time_names == ("3s", "5s", "8s")
    np.testing.assert_allclose(t.min_ade[0], 0.0, atol=1e-6)
    np.testing.assert_allclose(t.min_fde[0], 0.0, atol=1e-6)
    np.testing.assert_array_equal(t.miss[0], 0.0)
    np.testing.assert_array_equal(t.best_mode[0], 0)
    np.testing.assert_allclose(t.best_mode_probability[0], 0.25)
    np.testing.assert_allclose(t.mode_probabilities[0], [0.25, 0.75])
    assert t.object_types[0] == ObjectType.VEHICLE and t.track_ids[0] == 7


def test_unmeasured_horizon_is_empty() -> None:
    sc, preds = straight_scenario()
    sc.tracks.valid[0, 80:] = False  # no ground truth at 8 s (track step 90)
    t = evaluate_predictions(preds, [sc], per_target=True).targets
    assert t is not None
    assert np.isnan(t.min_fde[0, 2]) and np.isnan(t.miss[0, 2]) and t.best_mode[0, 2] == -1
    assert not np.isnan(t.min_ade[0, 2])  # ADE averages the valid steps up to 8 s
    agg = t.aggregate()
    assert agg["min_fde"][2] == 0.0 and agg["min_fde"][3] == -1.0  # measured none / no pedestrian


def test_csv_round_trip(tmp_path: Path, build: SimpleNamespace) -> None:
    preds, scenarios = batch_to_inputs(build.random_batch(3, b=5))
    t = evaluate_predictions(preds, scenarios, per_target=True).targets
    assert t is not None
    path = t.write_csv(tmp_path / "targets.csv")
    lines = path.read_text().splitlines()
    assert len(lines) == t.num_targets + 1
    assert lines[0].startswith("scenario_id,track_id,object_type,trajectory_type,min_ade_3s,")
    back = TargetMetrics.read_csv(path)
    np.testing.assert_array_equal(back.track_ids, t.track_ids)
    np.testing.assert_array_equal(back.scenario_ids, t.scenario_ids)
    np.testing.assert_array_equal(back.object_types, t.object_types)
    np.testing.assert_array_equal(back.best_mode, t.best_mode)
    np.testing.assert_allclose(back.min_ade, t.min_ade, rtol=1e-5)
    np.testing.assert_allclose(back.mode_probabilities, t.mode_probabilities, rtol=1e-5)
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(DataError, match=r"bad\.csv: not a per-target CSV"):
        TargetMetrics.read_csv(tmp_path / "bad.csv")


def test_real_scenario_rows(one_scenario_path: Path) -> None:
    from golfer.io import read_scenarios
    from golfer.predict.baseline import ConstantVelocityConfig, constant_velocity_scenario

    sc = next(iter(read_scenarios(one_scenario_path)))
    preds = constant_velocity_scenario(sc, ConstantVelocityConfig((0.5, 1.0, 1.5)))
    result = evaluate_predictions(preds, [sc], per_target=True)
    t = result.targets
    assert t is not None and t.num_targets == 3 == result.num_targets
    assert t.track_ids.tolist() == [2320, 1676, 1675]  # tracks_to_predict order
    assert np.isnan(t.min_fde[1, 2])  # track 1676 is invalid at 8 s (README)
    for name in AGGREGATED:
        np.testing.assert_allclose(t.aggregate()[name], getattr(result, name), atol=1e-6)


def test_calibration_of_a_hand_made_table() -> None:
    """Two targets, two modes each: the p = 0.75 mode is best once, the p = 0.25 mode once."""
    t = TargetMetrics(
        scenario_ids=np.array(["a", "b", "c"]),
        track_ids=np.array([1, 2, 3], np.int64),
        object_types=np.ones(3, np.int64),
        trajectory_types=np.zeros(3, np.int64),
        time_names=("8s",),
        min_ade=np.ones((3, 1)),
        min_fde=np.ones((3, 1)),
        miss=np.zeros((3, 1)),
        overlap=np.zeros((3, 1)),
        best_mode=np.array([[0], [1], [-1]]),  # the third target is not measured: left out
        best_mode_probability=np.array([[0.75], [0.25], [np.nan]]),
        mode_probabilities=np.array([[0.75, 0.25], [0.75, 0.25], [0.5, 0.5]]),
    )
    mean_p, observed, counts = t.calibration(bins=4)
    np.testing.assert_array_equal(counts, [0, 2, 0, 2])
    np.testing.assert_allclose(mean_p[[1, 3]], [0.25, 0.75])
    np.testing.assert_allclose(observed[[1, 3]], [0.5, 0.5])
    assert np.isnan(observed[0])
