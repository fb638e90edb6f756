"""Submission writer and validator against the official reference file."""

from __future__ import annotations

import json
import tarfile
from pathlib import Path

import numpy as np
import pytest

from golfer.challenge.submission import (
    SUBMISSION_FUTURE_INDEX,
    RequiredTargets,
    SubmissionMetadata,
    build_submission,
    format_parameter_count,
    parse_parameter_count,
    parse_shard,
    read_submission,
    scenario_messages,
    submission_to_arrays,
    validate_submission,
    write_submission,
)
from golfer.errors import ConfigError, DataError
from golfer.io import read_scenarios
from golfer.predict.baseline import ConstantVelocityConfig, constant_velocity
from golfer.predictions import Predictions

METADATA = SubmissionMetadata(account_name="me@example.com", unique_method_name="golfer-test")


def example_json(womd_dir: Path) -> dict:
    return json.loads((womd_dir / "example_submission.json").read_text())


def test_submitted_steps_are_track_steps_15_to_90() -> None:
    assert SUBMISSION_FUTURE_INDEX.tolist() == [4 + 5 * i for i in range(16)]


def test_reference_bytes_reproduced(womd_dir: Path) -> None:
    d = example_json(womd_dir)
    ref = (womd_dir / "example_submission.binproto").read_bytes()
    msg = parse_shard(ref)
    assert msg.scenario_predictions[0].scenario_id == d["scenario_id"]
    validate_submission([msg])
    arrays = submission_to_arrays([msg])
    objs = d["predictions"]
    np.testing.assert_array_equal(arrays["object_ids"], [o["object_id"] for o in objs])
    conf = np.array([[t["confidence"] for t in o["trajectories"]] for o in objs], np.float32)
    np.testing.assert_array_equal(arrays["confidences"], conf)
    pts = np.array(
        [[np.stack([t["center_x"], t["center_y"]], -1) for t in o["trajectories"]] for o in objs],
        np.float32,
    )
    np.testing.assert_array_equal(arrays["points_xy"], pts)
    # Our writer, fed the same numbers and metadata, gives the same bytes.
    md = SubmissionMetadata(
        account_name=d["account_name"],
        unique_method_name=d["unique_method_name"],
        authors=tuple(d["authors"]),
        affiliation=d["affiliation"],
        description=d["description"],
        method_link=d["method_link"],
        num_model_parameters=d["num_model_parameters"],
    )
    ids = arrays["object_ids"]
    # Upsample to 80 steps so that the full path (Predictions -> shards) is exercised.
    traj = np.zeros((len(ids), pts.shape[1], 80, 2), np.float32)
    traj[:, :, SUBMISSION_FUTURE_INDEX] = pts
    preds = Predictions(
        scenario_ids=np.array([d["scenario_id"]] * len(ids)),
        track_ids=ids,
        object_types=np.array([2, 1, 1], np.int8),
        trajectories_xy=traj,
        scores=conf,
    )
    (shard,) = build_submission(preds, md)
    assert shard.SerializeToString(deterministic=True) == ref
    direct = scenario_messages(preds.scenario_ids, ids, pts, conf)
    assert direct[0] == msg.scenario_predictions[0]


def test_write_read_validate_real_scenario(tmp_path: Path, one_scenario_path: Path) -> None:
    scenarios = list(read_scenarios(one_scenario_path))
    required = RequiredTargets.from_scenarios(scenarios)
    assert sorted(required.track_ids.tolist()) == [1675, 1676, 2320]
    config = ConstantVelocityConfig(speed_factors=(1.0, 0.8, 1.2, 0.5, 1.5, 0.0, 2.0))
    preds = constant_velocity(scenarios, config)
    out = tmp_path / "sub.tar.gz"
    summary = write_submission(out, preds, METADATA, required=required)
    assert summary.num_objects == 3 and summary.num_shards == 1 and summary.truncated_modes == 3
    with tarfile.open(out) as tar:
        assert tar.getnames() == ["sub.binproto-00000-of-00001"]
    shards = read_submission(out)
    validate_submission(shards, required)
    arrays = submission_to_arrays(shards)
    assert arrays["points_xy"].shape == (3, 6, 16, 2)
    conf = arrays["confidences"]
    assert (np.diff(conf, axis=1) <= 0).all()
    # The top-scored mode is the plain rollout (factor 1), sampled at track steps 15..90.
    row = int(np.flatnonzero(preds.track_ids == arrays["object_ids"][0])[0])
    np.testing.assert_array_equal(
        arrays["points_xy"][0, 0], preds.trajectories_xy[row, 0, SUBMISSION_FUTURE_INDEX]
    )
    # Writing the same twice gives identical bytes (no timestamps in the archive).
    again = tmp_path / "again" / "sub.tar.gz"
    write_submission(again, preds, METADATA, required=required)
    assert again.read_bytes() == out.read_bytes()


def test_sharding(tmp_path: Path) -> None:
    n = 10
    preds = Predictions(
        scenario_ids=np.array([f"s{i // 2}" for i in range(n)]),
        track_ids=np.arange(n, dtype=np.int64),
        object_types=np.ones(n, np.int8),
        trajectories_xy=np.zeros((n, 6, 80, 2), np.float32),
        scores=np.full((n, 6), 1 / 6, np.float32),
    )
    summary = write_submission(tmp_path / "x.tar.gz", preds, METADATA, max_scenarios_per_shard=2)
    assert summary.num_shards == 3 and summary.num_scenarios == 5
    shards = read_submission(tmp_path / "x.tar.gz")
    assert [len(s.scenario_predictions) for s in shards] == [2, 2, 1]
    assert all(s.account_name == "me@example.com" for s in shards)
    small = build_submission(preds, METADATA, max_shard_bytes=3000)
    assert len(small) > 1 and all(s.ByteSize() <= 3000 for s in small)
    validate_submission(small)


def test_validator_refuses(tmp_path: Path) -> None:
    preds = Predictions(
        scenario_ids=np.array(["a", "a"]),
        track_ids=np.array([1, 2], np.int64),
        object_types=np.ones(2, np.int8),
        trajectories_xy=np.zeros((2, 1, 80, 2), np.float32),
        scores=np.ones((2, 1), np.float32),
    )
    required = RequiredTargets(np.array(["a", "a", "b"]), np.array([1, 2, 5], np.int64))
    out = tmp_path / "s.tar.gz"
    with pytest.raises(
        DataError, match=r"1 required targets have no prediction: \(scenario b, track 5\)"
    ):
        write_submission(out, preds, METADATA, required=required)
    assert not out.exists() and not list(tmp_path.iterdir())
    nine = Predictions(
        scenario_ids=np.array(["a"] * 9),
        track_ids=np.arange(9, dtype=np.int64),
        object_types=np.ones(9, np.int8),
        trajectories_xy=np.zeros((9, 1, 80, 2), np.float32),
        scores=np.ones((9, 1), np.float32),
    )
    with pytest.raises(DataError, match="more than 8"):
        write_submission(out, nine, METADATA)
    # A shard with a wrong size or a NaN is refused by the validator.
    (shard,) = build_submission(preds, METADATA)
    shard.scenario_predictions[0].single_predictions.predictions[0].trajectories[
        0
    ].trajectory.center_x.append(1.0)
    with pytest.raises(DataError, match="17/16 points"):
        validate_submission([shard])
    (shard,) = build_submission(preds, METADATA)
    shard.scenario_predictions[0].single_predictions.predictions[1].trajectories[
        0
    ].trajectory.center_y[3] = float("nan")
    with pytest.raises(DataError, match="object 2: value not finite"):
        validate_submission([shard])
    # Extra objects are dropped when the data says what is required.
    summary = write_submission(
        out, preds, METADATA, required=RequiredTargets(np.array(["a"]), np.array([2]))
    )
    assert summary.dropped_targets == 1 and summary.num_objects == 1
    with pytest.raises(DataError, match=r"\.tar\.gz"):
        write_submission(tmp_path / "s.zip", preds, METADATA)


def test_metadata_checks() -> None:
    with pytest.raises(ConfigError, match="account_name"):
        SubmissionMetadata(account_name="", unique_method_name="m")
    with pytest.raises(ConfigError, match="num_model_parameters"):
        SubmissionMetadata(account_name="a", unique_method_name="m", num_model_parameters="12")
    assert format_parameter_count(1_234_567) == "1M"
    assert format_parameter_count(480_000) == "480K"
    assert format_parameter_count(2_600_000_000) == "3B"


def test_interrupted_write_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    preds = Predictions(
        scenario_ids=np.array(["a"]),
        track_ids=np.array([1], np.int64),
        object_types=np.ones(1, np.int8),
        trajectories_xy=np.zeros((1, 1, 80, 2), np.float32),
        scores=np.ones((1, 1), np.float32),
    )
    out = tmp_path / "s.tar.gz"
    write_submission(out, preds, METADATA)
    before = out.read_bytes()

    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(tarfile.TarFile, "addfile", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_submission(out, preds, SubmissionMetadata(account_name="b", unique_method_name="c"))
    assert out.read_bytes() == before  # the earlier file is untouched
    assert [p.name for p in tmp_path.iterdir()] == ["s.tar.gz"]  # no temporary left


@pytest.mark.parametrize(
    ("text", "want"),
    [
        ("279k", "279K"),
        ("279K", "279K"),
        ("1.2M", "1.2M"),
        ("1.2m", "1.2M"),
        ("278913", "279K"),
        ("278,913", "279K"),
        (" 12 B ", "12B"),
        ("999", "1K"),
    ],
)
def test_parameter_counts_as_users_write_them(text: str, want: str) -> None:
    # The README's `--num-model-parameters 279k` was refused (issue 15, point 1).
    assert parse_parameter_count(text) == want
    SubmissionMetadata(account_name="a", unique_method_name="m", num_model_parameters=want)


@pytest.mark.parametrize("text", ["", "12.5", "k", "12Q", "-3K", "1e6"])
def test_bad_parameter_counts_name_the_value(text: str) -> None:
    with pytest.raises(ConfigError, match=r"num_model_parameters.*279K"):
        parse_parameter_count(text)
