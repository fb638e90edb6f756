"""Filling targets the feature pipeline skipped with the constant-velocity baseline."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from golfer.io import read_scenarios
from golfer.predict import fill_missing_targets, predict_baseline
from golfer.predict.baseline import constant_velocity
from golfer.predictions import Predictions


def test_fill_missing_targets(one_scenario_path: Path) -> None:
    cv = constant_velocity(read_scenarios(one_scenario_path))
    k = 6
    model_like = Predictions(
        scenario_ids=cv.scenario_ids[:1],
        track_ids=cv.track_ids[:1],
        object_types=cv.object_types[:1],
        trajectories_xy=np.repeat(cv.trajectories_xy[:1], k, axis=1) + 1.0,
        scores=np.full((1, k), 1 / k, np.float32),
    )
    filled, count = fill_missing_targets(model_like, cv)
    assert count == 2 and filled.num_targets == 3 and filled.num_modes == k
    assert sorted(filled.track_ids.tolist()) == sorted(cv.track_ids.tolist())
    np.testing.assert_array_equal(filled.trajectories_xy[0], model_like.trajectories_xy[0])
    # Filled targets: the rollout first with score 1, copies with score 0.
    np.testing.assert_array_equal(filled.scores[1:], [[1, 0, 0, 0, 0, 0]] * 2)
    np.testing.assert_array_equal(filled.trajectories_xy[1:, 0], cv.trajectories_xy[1:, 0])
    again, none = fill_missing_targets(filled, cv)
    assert none == 0 and again is filled


def test_predict_baseline_covers_every_target(one_scenario_path: Path) -> None:
    result = predict_baseline(one_scenario_path)
    assert result.num_models == 0 and result.predictions.num_targets == 3


def test_cli_refuses_contradicting_flags(
    tmp_path: Path, one_scenario_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from golfer.cli.main import main

    out = tmp_path / "p.npz"
    common = ["predict", "--data", str(one_scenario_path), "--out", str(out)]
    assert main([*common, "--checkpoint", "c.pt", "--baseline", "constant-velocity"]) == 2
    assert "not both" in capsys.readouterr().err
    assert main([*common, "--checkpoint", "c.pt", "--speed-factor", "2"]) == 2
    assert "--speed-factor needs --baseline" in capsys.readouterr().err
    assert not out.exists()
