"""Predictions container: validation and the atomic file format."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from golfer.errors import DataError
from golfer.predictions import Predictions


def make(n: int = 3, k: int = 2) -> Predictions:
    rng = np.random.default_rng(1)
    return Predictions(
        scenario_ids=np.array([f"s{i // 2}" for i in range(n)]),
        track_ids=np.arange(n, dtype=np.int64),
        object_types=np.ones(n, np.int8),
        trajectories_xy=rng.normal(size=(n, k, 80, 2)).astype(np.float32),
        scores=np.full((n, k), 1.0 / k, np.float32),
    )


def test_save_load_round_trip(tmp_path: Path) -> None:
    p = make()
    path = tmp_path / "sub" / "pred.npz"
    p.save(path)
    q = Predictions.load(path)
    for name in ("scenario_ids", "track_ids", "object_types", "trajectories_xy", "scores"):
        assert np.array_equal(getattr(p, name), getattr(q, name))
    assert not list(path.parent.glob("*.tmp"))


def test_validation_errors() -> None:
    p = make()
    with pytest.raises(
        DataError, match=r"trajectories_xy: non-finite values for scenario \w+ track"
    ):
        Predictions(
            p.scenario_ids, p.track_ids, p.object_types, p.trajectories_xy * np.nan, p.scores
        )
    with pytest.raises(DataError, match="scenario a track 0 occurs 2 times"):  # issue 17 (11)
        Predictions(
            np.array(["a", "a", "b"]),
            np.zeros(3, np.int64),
            p.object_types,
            p.trajectories_xy,
            p.scores,
        )
    with pytest.raises(DataError, match="trajectories_xy"):
        Predictions(
            p.scenario_ids, p.track_ids, p.object_types, p.trajectories_xy[:, :, :16], p.scores
        )


def test_load_names_bad_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(DataError, match=r"bad\.npz"):
        Predictions.load(bad)
    with pytest.raises(DataError, match="not found"):
        Predictions.load(tmp_path / "none.npz")


def test_concatenate_and_select() -> None:
    p = make(4)
    both = Predictions.concatenate([p.select(np.arange(2)), p.select(np.arange(2, 4))])
    assert np.array_equal(both.trajectories_xy, p.trajectories_xy)
    assert both.num_targets == 4 and both.num_modes == 2


def test_challenge_modes_keep_the_six_best_by_score() -> None:
    p = make(n=2, k=8)
    scores = np.array([[0.1, 0.9, 0.3, 0.8, 0.2, 0.7, 0.05, 0.6]] * 2, np.float32)
    p = Predictions(p.scenario_ids, p.track_ids, p.object_types, p.trajectories_xy, scores)
    cut = p.challenge_modes()
    assert cut.num_modes == 6
    assert cut.scores[0].tolist() == pytest.approx([0.9, 0.8, 0.7, 0.6, 0.3, 0.2])
    np.testing.assert_array_equal(cut.trajectories_xy[:, 0], p.trajectories_xy[:, 1])


def test_concatenating_nothing_and_zero_modes_say_what_is_wrong() -> None:
    # Issue 17 (10, 11): "nothing to concatenate", and a file with K = 0 passed as valid.
    with pytest.raises(DataError, match="no target was predicted"):
        Predictions.concatenate([])
    p = make()
    with pytest.raises(DataError, match="zero trajectories"):
        Predictions(
            p.scenario_ids, p.track_ids, p.object_types, p.trajectories_xy[:, :0], p.scores[:, :0]
        )
