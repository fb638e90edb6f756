"""golfer's protos against files written with the official ones."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import unknown_fields

from golfer.io.protos import map_pb2, scenario_pb2, submission_pb2


def test_official_submission_parses_and_reserializes(womd_dir: Path) -> None:
    raw = (womd_dir / "example_submission.binproto").read_bytes()
    expected = json.loads((womd_dir / "example_submission.json").read_text())
    sub = submission_pb2.MotionChallengeSubmission.FromString(raw)
    assert sub.SerializeToString() == raw
    assert len(unknown_fields.UnknownFieldSet(sub)) == 0  # every official field is known
    for key in (
        "account_name",
        "unique_method_name",
        "affiliation",
        "description",
        "method_link",
        "uses_lidar_data",
        "uses_camera_data",
        "uses_public_model_pretraining",
        "num_model_parameters",
    ):
        assert getattr(sub, key) == expected[key], key
    assert list(sub.authors) == expected["authors"]
    assert sub.submission_type == expected["submission_type_value"]
    assert sub.submission_type == submission_pb2.MotionChallengeSubmission.MOTION_PREDICTION
    (scenario,) = sub.scenario_predictions
    assert scenario.scenario_id == expected["scenario_id"]
    assert scenario.WhichOneof("prediction_set") == "single_predictions"
    preds = scenario.single_predictions.predictions
    assert [p.object_id for p in preds] == [p["object_id"] for p in expected["predictions"]]
    for got, want in zip(preds, expected["predictions"]):
        for traj, ref in zip(got.trajectories, want["trajectories"]):
            assert traj.confidence == np.float32(ref["confidence"])
            np.testing.assert_array_equal(
                np.array(traj.trajectory.center_x, np.float32), np.float32(ref["center_x"])
            )
            np.testing.assert_array_equal(
                np.array(traj.trajectory.center_y, np.float32), np.float32(ref["center_y"])
            )


def test_unknown_and_sensor_fields_survive_parse_and_serialize() -> None:
    lidar = map_pb2.MapPoint(x=1.0).SerializeToString()  # any embedded message
    msg = scenario_pb2.Scenario(scenario_id="s")
    msg.compressed_frame_laser_data.append(lidar)
    raw = msg.SerializeToString() + bytes([(99 << 3 | 2) & 0x7F | 0x80, 99 >> 4, 1, 0x2A])
    again = scenario_pb2.Scenario.FromString(raw)
    assert list(again.compressed_frame_laser_data) == [lidar]
    assert again.SerializeToString() == raw


def test_enum_values_match_constants() -> None:
    from golfer.constants import (
        Difficulty,
        LaneType,
        ObjectType,
        RoadEdgeType,
        RoadLineType,
        SignalState,
    )

    pairs = [
        (scenario_pb2.Track.ObjectType, ObjectType, "TYPE_"),
        (scenario_pb2.RequiredPrediction.DifficultyLevel, Difficulty, ""),
        (map_pb2.LaneCenter.LaneType, LaneType, "TYPE_"),
        (map_pb2.RoadLine.RoadLineType, RoadLineType, "TYPE_"),
        (map_pb2.TrafficSignalLaneState.State, SignalState, "LANE_STATE_"),
    ]
    for proto_enum, ours, prefix in pairs:
        assert {proto_enum.Name(v.value): v.value for v in ours} == {
            prefix + v.name: v.value for v in ours
        }
    names = {v.value: v.name for v in RoadEdgeType}
    assert map_pb2.RoadEdge.RoadEdgeType.Name(RoadEdgeType.MEDIAN) == "TYPE_ROAD_EDGE_" + names[2]


def test_generated_modules_match_the_proto_files(tmp_path: Path) -> None:
    pytest.importorskip("grpc_tools")
    repo = Path(__file__).resolve().parents[2]
    subprocess.run(
        ["bash", str(repo / "scripts" / "gen_protos.sh"), str(tmp_path)],
        check=True,
        capture_output=True,
        env={**os.environ, "PYTHON": sys.executable},
    )
    fresh = tmp_path / "golfer" / "io" / "protos"
    committed = repo / "src" / "golfer" / "io" / "protos"
    names = sorted(p.name for p in fresh.iterdir())
    assert names == sorted(p.name for p in committed.glob("*_pb2.py*"))
    for name in names:
        assert (fresh / name).read_text() == (committed / name).read_text(), (
            f"{name} is stale: run bash scripts/gen_protos.sh"
        )
