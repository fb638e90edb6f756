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


# --- issue 17, point 1: model failures and read errors are never baseline output ----------


def _checkpoint(tmp_path: Path, nan: bool = False) -> object:
    import torch
    from golfer_testing.experiments import tiny_experiment

    from golfer.experiment.checkpoint import LoadedCheckpoint
    from golfer.model import GolferModel

    config = tiny_experiment()
    torch.manual_seed(0)
    model = GolferModel(config.model)
    if nan:
        with torch.no_grad():
            next(model.parameters()).fill_(float("nan"))
    return LoadedCheckpoint(path=tmp_path / "c.pt", config=config, model=model.eval(), step=1)


def _files_with_a_truncated_middle(tmp_path: Path, one_scenario_path: Path) -> list[Path]:
    import dataclasses

    from golfer.io import write_scenarios

    (scenario,) = read_scenarios(one_scenario_path)
    paths = []
    for name in "abc":
        path = tmp_path / f"{name}.tfrecord"
        write_scenarios(path, [dataclasses.replace(scenario, scenario_id=f"{name}0")])
        paths.append(path)
    data = paths[1].read_bytes()
    paths[1].write_bytes(data + data[: len(data) // 2])  # b: record 1 truncated
    return paths


def test_a_read_error_stops_predict_instead_of_filling(
    tmp_path: Path, one_scenario_path: Path
) -> None:
    # On main: rc 0, c never read, every target of a equal to the constant-velocity baseline.
    from golfer.errors import RecordError
    from golfer.predict import predict_checkpoints

    files = _files_with_a_truncated_middle(tmp_path, one_scenario_path)
    with pytest.raises(RecordError, match=r"b.tfrecord, record 1: truncated"):
        predict_checkpoints([_checkpoint(tmp_path)], files)  # type: ignore[list-item]
    with pytest.raises(RecordError, match=r"b.tfrecord, record 1"):
        predict_baseline(files)
    result = predict_checkpoints([_checkpoint(tmp_path)], files, skip_corrupt=True)  # type: ignore[list-item]
    assert len(result.corrupt_records) == 1 and "b.tfrecord, record 1" in result.corrupt_records[0]
    assert result.num_filled == 0
    p = result.predictions
    assert p.num_targets == 9 and sorted(set(p.scenario_ids.tolist())) == ["a0", "b0", "c0"]
    cv = predict_baseline(files[0]).predictions
    ours = p.select(p.scenario_ids == "a0")
    assert not np.allclose(ours.trajectories_xy[:, 0], cv.trajectories_xy[:, 0])


def test_a_model_with_non_finite_outputs_is_an_error(
    tmp_path: Path, one_scenario_path: Path
) -> None:
    # On main: a "successful" file of constant-velocity trajectories.
    from golfer.errors import CheckpointError
    from golfer.predict import predict_checkpoints

    with pytest.raises(CheckpointError, match=r"c.pt: the model gives non-finite outputs"):
        predict_checkpoints([_checkpoint(tmp_path, nan=True)], one_scenario_path)  # type: ignore[list-item]


def test_no_tracks_to_predict_is_the_same_error_with_a_checkpoint_and_the_baseline(
    tmp_path: Path, one_scenario_path: Path
) -> None:
    import dataclasses

    from golfer.errors import DataError
    from golfer.io import write_scenarios
    from golfer.predict import predict_checkpoints

    (scenario,) = read_scenarios(one_scenario_path)
    none = dataclasses.replace(
        scenario,
        tracks_to_predict=np.zeros(0, np.int64),
        tracks_to_predict_difficulty=np.zeros(0, np.int8),
    )
    path = tmp_path / "none.tfrecord"
    write_scenarios(path, [none])
    with pytest.raises(DataError, match="no tracks_to_predict"):
        predict_baseline(path)
    with pytest.raises(DataError, match="no tracks_to_predict"):
        predict_checkpoints([_checkpoint(tmp_path)], path)  # type: ignore[list-item]
