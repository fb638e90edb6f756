"""evaluate_predictions: Predictions x Scenarios -> metrics, on hand-made and real scenarios."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from golfer.errors import DataError
from golfer.metrics import METRIC_NAMES, EvaluationResult, evaluate_predictions, motion_metrics
from golfer.predictions import Predictions
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals

STEPS = np.arange(15, 91, 5)
REAL_CASES = ["p01", "p02", "p03", "p04", "p05", "p06", "p07", "p08", "p09", "p12"]


def make_scenario(
    sid: str, gt: np.ndarray, valid: np.ndarray, types: np.ndarray, ids: np.ndarray, ttp: np.ndarray
) -> Scenario:
    """A scenario from op-style GT (A, T, 7)."""
    a, t = valid.shape
    f32 = lambda c: np.ascontiguousarray(gt[..., c], dtype=np.float32)  # noqa: E731
    tracks = Tracks(
        ids=ids.astype(np.int64),
        object_types=types.astype(np.int8),
        x=gt[..., 0].astype(np.float64),
        y=gt[..., 1].astype(np.float64),
        z=np.zeros((a, t)),
        length=f32(2),
        width=f32(3),
        height=np.ones((a, t), np.float32),
        heading=f32(4),
        velocity_x=f32(5),
        velocity_y=f32(6),
        valid=valid.copy(),
    )
    return Scenario(
        scenario_id=sid,
        timestamps_seconds=np.arange(t) * 0.1,
        current_time_index=10,
        sdc_track_index=0,
        tracks=tracks,
        tracks_to_predict=ttp.astype(np.int64),
        tracks_to_predict_difficulty=np.zeros(len(ttp), np.int8),
        objects_of_interest=np.zeros(0, np.int64),
        map=MapFeatures.empty(),
        signals=TrafficSignals.empty(t),
    )


def to_10hz(pred_2hz: np.ndarray) -> np.ndarray:
    """(..., 16, 2) 2 Hz points -> (..., 80, 2) with them at future indices 4, 9, ..., 79 and
    junk elsewhere (only the subsampled points may count)."""
    out = np.full((*pred_2hz.shape[:-2], 80, 2), 1e4, np.float32)
    out[..., STEPS - 11, :] = pred_2hz
    return out


def batch_to_inputs(batch: dict[str, Any]) -> tuple[Predictions, list[Scenario]]:
    """Scenarios and Predictions equivalent to a marginal op batch (N = 1)."""
    scenarios, sids, tids, types, trajs, scores = [], [], [], [], [], []
    b, a = batch["object_type"].shape
    for i in range(b):
        ids = 1000 + 7 * np.arange(a)
        mask = batch["prediction_ground_truth_indices_mask"][i, :, 0]
        ttp = batch["prediction_ground_truth_indices"][i, mask, 0]
        sid = f"scen{i:03d}"
        scenarios.append(
            make_scenario(
                sid,
                batch["ground_truth_trajectory"][i],
                batch["ground_truth_is_valid"][i],
                batch["object_type"][i],
                ids,
                ttp,
            )
        )
        sids += [sid] * len(ttp)
        tids += ids[ttp].tolist()
        types += batch["object_type"][i, ttp].tolist()
        trajs.append(to_10hz(batch["prediction_trajectory"][i, mask, :, 0]))
        scores.append(batch["prediction_score"][i, mask])
    preds = Predictions(
        scenario_ids=np.array(sids),
        track_ids=np.array(tids, np.int64),
        object_types=np.array(types, np.int8),
        trajectories_xy=np.concatenate(trajs),
        scores=np.concatenate(scores).astype(np.float32),
    )
    return preds, scenarios


def assert_close(a: Any, b: Any, ade_tol: float = 1e-6) -> None:
    for name in METRIC_NAMES:
        tol = ade_tol if name in ("min_ade", "min_fde") else 1e-6
        np.testing.assert_allclose(
            getattr(a, name), getattr(b, name), rtol=0, atol=tol, err_msg=name
        )


@pytest.fixture(scope="module")
def data(build: SimpleNamespace) -> tuple[dict[str, Any], Predictions, list[Scenario]]:
    batch = build.random_batch(5, b=9)
    preds, scenarios = batch_to_inputs(batch)
    return batch, preds, scenarios


def test_equals_motion_metrics_on_the_same_data(
    data: tuple[Any, Predictions, list[Scenario]],
) -> None:
    batch, preds, scenarios = data
    expected = motion_metrics(**batch)
    for chunk in (1, 4, 32):
        result = evaluate_predictions(preds, iter(scenarios), chunk_size=chunk)
        assert isinstance(result, EvaluationResult)
        assert_close(result, expected)
    assert result.num_scenarios == 9
    assert result.num_targets == int(batch["prediction_ground_truth_indices_mask"].sum())


def test_order_of_predictions_and_scenarios_does_not_matter(
    data: tuple[Any, Predictions, list[Scenario]],
) -> None:
    _, preds, scenarios = data
    rng = np.random.default_rng(0)
    a = evaluate_predictions(preds, scenarios)
    b = evaluate_predictions(
        preds.select(rng.permutation(preds.num_targets)), scenarios[::-1], chunk_size=2
    )
    assert_close(a, b, ade_tol=1e-7)


def test_missing_predictions_are_named(data: tuple[Any, Predictions, list[Scenario]]) -> None:
    _, preds, scenarios = data
    keep = np.ones(preds.num_targets, bool)
    keep[[0, 5]] = False
    partial = preds.select(keep)
    pairs = [f"({preds.scenario_ids[i]}, {preds.track_ids[i]})" for i in (0, 5)]
    with pytest.raises(DataError, match="do not cover 2 required") as info:
        evaluate_predictions(partial, scenarios)
    for pair in pairs:
        assert pair in str(info.value)
    result = evaluate_predictions(partial, scenarios, allow_missing=True)
    assert result.num_missing == 2
    assert result.num_targets == preds.num_targets - 2
    assert "2 required tracks without predictions skipped" in result.format_table()


def test_extra_predictions_are_ignored(data: tuple[Any, Predictions, list[Scenario]]) -> None:
    _, preds, scenarios = data
    a = evaluate_predictions(preds, scenarios[:4])
    sel = np.isin(preds.scenario_ids, [s.scenario_id for s in scenarios[:4]])
    b = evaluate_predictions(preds.select(sel), scenarios[:4])
    assert_close(a, b, ade_tol=0)


def test_testing_split_and_empty_input_are_data_errors(
    data: tuple[Any, Predictions, list[Scenario]],
) -> None:
    batch, preds, _ = data
    gt = batch["ground_truth_trajectory"][0, :, :11]
    history_only = make_scenario(
        "test0",
        gt,
        batch["ground_truth_is_valid"][0, :, :11],
        batch["object_type"][0],
        np.arange(gt.shape[0]),
        np.array([0]),
    )
    with pytest.raises(DataError, match=r"scenario test0: 11 steps.*testing-split"):
        evaluate_predictions(preds, [history_only])
    with pytest.raises(DataError, match="no scenarios"):
        evaluate_predictions(preds, [])


def test_only_the_first_six_modes_by_index_count(build: SimpleNamespace) -> None:
    gt, valid = build.straight_agents(1, speed=20.0)
    pred = build.gt_predictions(gt, k=8)
    pred[0, :6, :, 1] += 30.0
    scenario = make_scenario("s", gt, valid, np.array([1]), np.array([5]), np.array([0]))
    preds = Predictions(
        scenario_ids=np.array(["s"]),
        track_ids=np.array([5]),
        object_types=np.array([1], np.int8),
        trajectories_xy=to_10hz(pred.astype(np.float32)),
        scores=np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6, 0.4]], np.float32),  # unsorted
    )
    r = evaluate_predictions(preds, [scenario])
    assert (r.miss_rate[:3] == 1.0).all()
    assert (r.min_ade[3:] == -1).all()
    d = json.loads(json.dumps(r.to_dict()))
    assert d["num_scenarios"] == 1 and d["summary"]["miss_rate"] == 1.0


# --- the real scenario ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def real_scenario(one_scenario_path: Path) -> Scenario:
    io = pytest.importorskip("golfer.io")
    return next(iter(io.read_scenarios(one_scenario_path)))


@pytest.mark.parametrize("prefix", REAL_CASES)
def test_real_scenario_matches_golden(
    real_scenario: Scenario, metrics_golden_dir: Path, prefix: str
) -> None:
    (path,) = metrics_golden_dir.glob(f"{prefix}_*.npz")
    with np.load(path) as z:
        case = {k: z[k] for k in z.files}
    idx = case["prediction_ground_truth_indices"][0, :, 0]
    preds = Predictions(
        scenario_ids=np.array([real_scenario.scenario_id] * len(idx)),
        track_ids=real_scenario.tracks.ids[idx],
        object_types=real_scenario.tracks.object_types[idx],
        trajectories_xy=to_10hz(case["prediction_trajectory"][0, :, :, 0]),
        scores=case["prediction_score"][0],
    )
    result = evaluate_predictions(preds, [real_scenario])
    for name in METRIC_NAMES:  # README tolerances
        tol = 1e-6 if name in ("miss_rate", "overlap_rate") else 1e-5
        np.testing.assert_array_equal(getattr(result, name) == -1, case[name] == -1)
        np.testing.assert_allclose(getattr(result, name), case[name], atol=tol, err_msg=name)


def test_example_submission_official_metrics(real_scenario: Scenario, womd_dir: Path) -> None:
    sub = json.loads((womd_dir / "example_submission.json").read_text())
    assert sub["scenario_id"] == real_scenario.scenario_id
    objs = sub["predictions"]
    traj = np.array(
        [[np.stack([t["center_x"], t["center_y"]], -1) for t in o["trajectories"]] for o in objs],
        np.float32,
    )
    preds = Predictions(
        scenario_ids=np.array([sub["scenario_id"]] * len(objs)),
        track_ids=np.array([o["object_id"] for o in objs], np.int64),
        object_types=real_scenario.tracks.object_types[[o["track_index"] for o in objs]],
        trajectories_xy=to_10hz(traj),
        scores=np.array([[t["confidence"] for t in o["trajectories"]] for o in objs], np.float32),
    )
    result = evaluate_predictions(preds, [real_scenario])
    official = sub["official_metrics_for_this_submission"]
    for name in METRIC_NAMES:
        np.testing.assert_allclose(getattr(result, name), official[name], atol=1e-5, err_msg=name)
    assert "TYPE_VEHICLE_5" in result.format_table()


def test_progress_bar_and_bad_chunk_size(data: tuple[Any, Predictions, list[Scenario]]) -> None:
    _, preds, scenarios = data
    a = evaluate_predictions(preds, scenarios[:2], progress=True)
    assert a.num_scenarios == 2
    with pytest.raises(ValueError, match="chunk_size"):
        evaluate_predictions(preds, scenarios, chunk_size=0)
