"""golfer.Predictor: one call from a run directory to world-frame predictions (issue 15)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

import golfer
from golfer.config import to_dict
from golfer.data import FeatureConfig, iter_scenario_batches
from golfer.errors import CheckpointError, ConfigError
from golfer.experiment import ExperimentConfig, save_checkpoint
from golfer.experiment.checkpoint import checkpoint_dir
from golfer.io import read_scenarios
from golfer.model import GolferModel, model_preset
from golfer.predict.ensemble import ensemble_predictions
from golfer.predict.inference import predict_batches
from golfer.predictions import Predictions

CONFIG = ExperimentConfig(
    features=FeatureConfig(max_agents=8, max_polylines=24, points_per_polyline=10),
    model=model_preset("small", hidden_dim=16, num_heads=2, decoder_hidden_dim=32),
)


def _run(tmp_path: Path, name: str, seed: int, *, zero: bool = False) -> Path:
    """A run directory with a freshly initialised (or all-zero) model as checkpoints/last.pt."""
    torch.manual_seed(seed)
    model = GolferModel(CONFIG.model)
    if zero:
        with torch.no_grad():
            for p in model.parameters():
                p.zero_()
    run = tmp_path / name
    state = {"config": to_dict(CONFIG), "step": 7, "model": model.state_dict()}
    save_checkpoint(checkpoint_dir(run) / "last.pt", state)
    return run


def _key_order(p: Predictions) -> np.ndarray:
    return np.lexsort((p.track_ids, p.scenario_ids))


def test_from_run_predicts_a_real_womd_file_like_the_three_call_path(
    tmp_path: Path, womd_dir: Path
) -> None:
    files = sorted(womd_dir.glob("*scenario*.tfrecord"))
    run = _run(tmp_path, "a", seed=0)
    predictor = golfer.Predictor.from_run(run, device="cpu")
    assert predictor.describe() == f"checkpoint {run / 'checkpoints' / 'last.pt'} (step 7)"
    from_files = predictor.predict(files)
    # The same numbers from the calls it replaces (checkpoint, features, model, world frame).
    loaded = predictor.checkpoints[0]
    batches = iter_scenario_batches(read_scenarios(files), CONFIG.features, 64)
    manual = predict_batches(loaded.model, batches, "cpu").sorted_by_score()
    a, b = from_files.select(_key_order(from_files)), manual.select(_key_order(manual))
    np.testing.assert_array_equal(a.track_ids, b.track_ids)
    np.testing.assert_allclose(a.trajectories_xy, b.trajectories_xy, atol=1e-4)
    assert from_files.num_modes == 6 and (np.diff(from_files.scores, axis=1) <= 1e-7).all()
    # One Scenario, or an iterable of them, give that scenario's rows.
    scenarios = list(read_scenarios(files))
    one = predictor.predict(scenarios[1])
    assert set(one.scenario_ids.tolist()) == {scenarios[1].scenario_id}
    want = from_files.select(from_files.scenario_ids == scenarios[1].scenario_id)
    np.testing.assert_allclose(one.trajectories_xy, want.trajectories_xy, atol=1e-4)
    from_iter = predictor.predict(iter(scenarios))
    assert from_iter.num_targets == from_files.num_targets


def test_predictions_are_in_the_world_frame(tmp_path: Path, one_scenario_path: Path) -> None:
    # An all-zero model predicts no motion in the target's frame: every point of every mode is
    # then the target's current world position.
    predictor = golfer.Predictor.from_run(_run(tmp_path, "z", seed=0, zero=True), device="cpu")
    scenario = next(iter(read_scenarios(one_scenario_path)))
    p = predictor.predict(scenario)
    tracks, cur = scenario.tracks, scenario.current_time_index
    for row, track_id in enumerate(p.track_ids.tolist()):
        i = int(np.flatnonzero(tracks.ids == track_id)[0])
        here = np.array([tracks.x[i, cur], tracks.y[i, cur]])
        np.testing.assert_allclose(
            p.trajectories_xy[row], np.broadcast_to(here, (6, 80, 2)), atol=1e-3
        )


def test_from_runs_is_the_kmeans_ensemble(tmp_path: Path, one_scenario_path: Path) -> None:
    runs = [_run(tmp_path, "a", seed=0), _run(tmp_path, "b", seed=1)]
    singles = [golfer.Predictor.from_run(r, device="cpu").predict(one_scenario_path) for r in runs]
    ensemble = golfer.Predictor.from_runs(runs, num_modes=4, device="cpu")
    assert "k-means ensemble of 2 checkpoints into 4 modes" in ensemble.describe()
    # A one-shot iterator works too: every model sees the same scenarios.
    got = ensemble.predict(iter(read_scenarios(one_scenario_path)))
    want = ensemble_predictions(singles, 4)
    got, want = got.select(_key_order(got)), want.select(_key_order(want))
    np.testing.assert_allclose(got.trajectories_xy, want.trajectories_xy, atol=1e-4)
    np.testing.assert_allclose(got.scores, want.scores, atol=1e-6)
    np.testing.assert_allclose(got.scores.sum(axis=1), 1.0, rtol=1e-5)


def test_constant_velocity_and_errors(tmp_path: Path, one_scenario_path: Path) -> None:
    cv = golfer.Predictor.constant_velocity([1.0, 0.5])
    p = cv.predict(one_scenario_path)
    assert p.num_modes == 2 and cv.describe() == "constant velocity, speed factor(s) 1, 0.5"
    scenario = next(iter(read_scenarios(one_scenario_path)))
    row = 0
    i = int(np.flatnonzero(scenario.tracks.ids == p.track_ids[row])[0])
    cur = scenario.current_time_index
    first = np.array([scenario.tracks.x[i, cur], scenario.tracks.y[i, cur]]) + 0.1 * np.array(
        [scenario.tracks.velocity_x[i, cur], scenario.tracks.velocity_y[i, cur]]
    )
    np.testing.assert_allclose(p.trajectories_xy[row, 0, 0], first, atol=1e-3)
    with pytest.raises(CheckpointError, match="no checkpoint in this directory"):
        golfer.Predictor.from_run(tmp_path)
    with pytest.raises(ConfigError, match="non-empty list"):
        golfer.Predictor.from_runs(str(tmp_path))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="batch_size"):
        golfer.Predictor.from_run(_run(tmp_path, "c", seed=0), batch_size=0)
