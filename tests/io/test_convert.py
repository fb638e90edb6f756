"""Conversion between the Scenario proto and the typed scenario, on hand-made and real data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from golfer.constants import MapFeatureKind, ObjectType
from golfer.errors import DataError
from golfer.io import (
    iter_records,
    parse_scenario,
    scenario_from_proto,
    scenario_to_bytes,
    scenario_to_proto,
)
from golfer.io.protos import scenario_pb2
from golfer.io.protos import scenario_view_pb2 as view_pb2

from .conftest import assert_same, full_proto, roundtrip


def test_hand_made_scenario_fields() -> None:
    sc = scenario_from_proto(full_proto())
    assert sc.scenario_id == "hand-made"
    assert sc.current_time_index == 1 and sc.sdc_track_index == 1 and sc.sdc_track_id == 9
    np.testing.assert_array_equal(sc.timestamps_seconds, [0.0, 0.1, 0.2])
    t = sc.tracks
    assert t.ids.tolist() == [7, 9, 11]
    assert t.object_types.tolist() == [ObjectType.VEHICLE, ObjectType.PEDESTRIAN, ObjectType.OTHER]
    assert t.valid.tolist() == [[True] * 3, [True] * 3, [False, True, True]]
    assert t.x[2].tolist() == [0.0, 111.0, 112.0] and t.z[2].tolist() == [0.0, 0.25, 0.5]
    assert t.heading[0, 0] == np.float32(-3.2)  # kept as stored, not wrapped
    m = sc.map
    assert m.ids.tolist() == [100, 101, 200, 201, 300, 400, 401, 402]
    assert m.kinds.tolist() == [0, 0, 1, 2, 3, 4, 5, 6]
    assert m.types.tolist() == [2, 3, 7, 2, 0, 0, 0, 0]
    assert m.points_xyz.lengths().tolist() == [4, 1, 3, 2, 1, 4, 4, 4]
    assert m.points_xyz[4].tolist() == [[3.0, 0.0, 0.0]]
    assert m.points_xyz[0][3].tolist() == [3.0, 1.5, 0.1]
    assert m.speed_limit_mph.tolist() == [25.0, 0, 0, 0, 0, 0, 0, 0]
    assert m.interpolating.tolist() == [True] + [False] * 7
    assert m.entry_lane_ids.values.tolist() == [101] and m.entry_lane_ids.offsets.tolist() == [
        0,
        1,
        1,
        1,
        1,
        1,
        1,
        1,
        1,
    ]
    assert m.exit_lane_ids.values.tolist() == [101, 102]
    assert m.stop_sign_lane_ids.values.tolist() == [100, 101]
    assert m.stop_sign_lane_ids.offsets[4:6].tolist() == [
        0,
        2,
    ]
    assert m.left_boundaries.values.tolist() == [[0, 3, 200, 6]]
    assert m.right_boundaries.values.tolist() == [[0, 1, 201, 0], [1, 3, 200, 1]]
    assert m.left_neighbors.values.tolist() == [[101, 0, 3, 1, 4]]
    assert m.right_neighbors.values.tolist() == [[102, 1, 2, 0, 1]]
    assert m.neighbor_boundaries.offsets.tolist() == [0, 2, 3]
    assert m.neighbor_boundaries.values.tolist() == [
        [0, 2, 200, 1],
        [2, 3, 200, 2],
        [1, 2, 201, 3],
    ]
    s = sc.signals
    assert s.valid.tolist() == [[False, False], [True, False], [True, True]]
    assert s.lane_ids.tolist() == [[0, 0], [100, 0], [100, 101]]
    assert s.states.tolist() == [[0, 0], [5, 0], [6, 6]]
    assert s.stop_points_xyz[2, 1].tolist() == [1.0, 2.0, 0.5]
    assert sc.tracks_to_predict.tolist() == [2, 0]
    assert sc.tracks_to_predict_difficulty.tolist() == [2, 0]
    assert sc.objects_of_interest.tolist() == [7, 11]


def test_hand_made_round_trip_is_exact() -> None:
    msg = full_proto()
    sc = scenario_from_proto(msg)
    assert_same(sc, roundtrip(sc))
    assert scenario_to_proto(sc) == msg


def _reversed_encoding(message: object) -> bytes:
    """``message`` with its fields written in reverse number order (valid protobuf)."""
    parts = []
    for fd, value in reversed(message.ListFields()):  # type: ignore[attr-defined]
        single = type(message)()
        if fd.message_type is not None:
            getattr(single, fd.name).CopyFrom(value)
        else:
            setattr(single, fd.name, value)
        parts.append(single.SerializeToString())
    return b"".join(parts)


def test_unusual_encodings_decode_like_protobuf() -> None:
    # Reversed field order, partly missing fields and repeated fields all go through the fast
    # path or its protobuf fallback; either way the result must equal protobuf's reading.
    msg = full_proto()
    expected = scenario_from_proto(msg)
    track = msg.tracks[0]
    states = [s.SerializeToString() for s in track.states]
    states[0] = _reversed_encoding(track.states[0])
    states[1] = scenario_pb2.ObjectState(center_x=111.0, valid=True).SerializeToString()
    states[2] = states[2] + scenario_pb2.ObjectState(heading=0.5).SerializeToString()
    raw = bytearray(b"".join(_frame(3, s) for s in states))
    track.ClearField("states")
    track.MergeFromString(bytes(raw))
    point = msg.map_features[0].lane.polyline[0]
    msg.map_features[0].lane.polyline[0].MergeFromString(_reversed_encoding(point))
    got = parse_scenario(msg.SerializeToString())
    ref = scenario_pb2.Scenario.FromString(msg.SerializeToString())
    assert got.tracks.x[0].tolist() == [s.center_x for s in ref.tracks[0].states]
    assert got.tracks.heading[0].tolist() == [np.float32(s.heading) for s in ref.tracks[0].states]
    assert got.tracks.heading[0, 2] == np.float32(0.5)
    assert got.tracks.length[0, 1] == 0.0 and got.tracks.valid[0].all()
    assert_same(got.map, expected.map)


def _frame(number: int, payload: bytes) -> bytes:
    assert len(payload) < 0x80
    return bytes([(number << 3) | 2, len(payload)]) + payload


def test_bad_messages_are_data_errors() -> None:
    with pytest.raises(DataError, match="not a Scenario"):
        parse_scenario(b"\xff\xff\xff")
    with pytest.raises(DataError, match="not a Scenario"):
        parse_scenario(b"")
    msg = full_proto()
    msg.tracks[0].states.add()
    with pytest.raises(DataError, match=r"track 0 \(id 7\) has 4 states"):
        parse_scenario(msg.SerializeToString())
    msg = full_proto()
    msg.tracks_to_predict.add(track_index=5)
    with pytest.raises(DataError, match="tracks_to_predict"):
        parse_scenario(msg.SerializeToString())
    # Inner bytes that are not protobuf: only the fast path's fallback decodes them.
    view = view_pb2.ScenarioView.FromString(full_proto().SerializeToString())
    view.tracks[0].states[1] = b"\xff" * 11
    with pytest.raises(DataError, match="track state"):
        parse_scenario(view.SerializeToString())
    view = view_pb2.ScenarioView.FromString(full_proto().SerializeToString())
    view.map_features[0].lane.polyline[1] = b"\x09\x00"
    with pytest.raises(DataError, match="map point"):
        parse_scenario(view.SerializeToString())


def test_values_outside_the_schema_are_data_errors() -> None:
    sc = scenario_from_proto(full_proto())
    sc.tracks.object_types[0] = 9
    with pytest.raises(DataError, match="scenario hand-made: cannot encode"):
        scenario_to_bytes(sc)


def test_empty_scenario_round_trip() -> None:
    msg = scenario_pb2.Scenario(scenario_id="empty")
    sc = parse_scenario(msg.SerializeToString())
    assert sc.tracks.num_tracks == 0 and sc.map.num_features == 0 and sc.num_steps == 0
    assert sc.signals.valid.shape == (0, 0)
    assert_same(sc, roundtrip(sc))


# --- real files --------------------------------------------------------------------------


def _facts(womd_dir: Path, name: str) -> dict:
    data = json.loads((womd_dir / name).read_text())
    return data


def _check_facts(path: Path, facts: dict) -> None:
    sc = parse_scenario(next(iter_records(path)))
    assert sc.scenario_id == facts["scenario_id"]
    assert sc.num_steps == facts["num_timestamps"]
    assert sc.current_time_index == facts["current_time_index"]
    first, current, last = facts["timestamps_seconds_first_current_last"]
    ts = sc.timestamps_seconds
    assert (ts[0], ts[sc.current_time_index], ts[-1]) == pytest.approx((first, current, last))
    t = sc.tracks
    assert t.num_tracks == facts["num_tracks"]
    names = {f"TYPE_{o.name}": int(np.sum(t.object_types == o)) for o in ObjectType}
    assert {k: v for k, v in names.items() if v} == facts["track_object_type_counts"]
    assert int(t.valid[:, sc.current_time_index].sum()) == facts["num_tracks_valid_at_current"]
    assert sc.sdc_track_index == facts["sdc_track_index"] and sc.sdc_track_id == facts["sdc_id"]
    i = sc.sdc_track_index
    first_valid = int(np.flatnonzero(t.valid[i])[0])
    assert first_valid == facts["sdc_first_valid_state_index"]
    state = facts["sdc_first_valid_state"]
    assert t.x[i, first_valid] == state["x"] and t.y[i, first_valid] == state["y"]
    for name in ("heading", "length", "width", "velocity_x", "velocity_y"):
        assert getattr(t, name)[i, first_valid] == np.float32(state[name]), name
    assert int(t.valid[i].sum()) == facts["sdc_num_valid_states"]
    difficulty = {"NONE": 0, "LEVEL_1": 1, "LEVEL_2": 2}
    ttp = facts["tracks_to_predict"]
    assert sc.tracks_to_predict.tolist() == [r["track_index"] for r in ttp]
    assert sc.tracks_to_predict_difficulty.tolist() == [difficulty[r["difficulty"]] for r in ttp]
    for r in ttp:
        k = r["track_index"]
        assert t.ids[k] == r["id"] and t.object_types[k] == r["object_type_value"]
        assert np.flatnonzero(~t.valid[k]).tolist() == r["invalid_state_indices"]
        cs = r["current_state"]
        c = sc.current_time_index
        assert (t.x[k, c], t.y[k, c], t.z[k, c]) == (cs["center_x"], cs["center_y"], cs["center_z"])
        assert t.heading[k, c] == np.float32(cs["heading"])
        assert t.velocity_x[k, c] == np.float32(cs["velocity_x"])


def test_one_scenario_facts(womd_dir: Path, one_scenario_path: Path) -> None:
    _check_facts(one_scenario_path, _facts(womd_dir, "motion_data_one_scenario.facts.json"))
    sc = parse_scenario(next(iter_records(one_scenario_path)))
    counts = np.bincount(sc.map.kinds, minlength=len(MapFeatureKind)).tolist()
    assert counts == [199, 59, 28, 8, 4, 3, 0]
    per_kind = np.bincount(
        sc.map.kinds, weights=sc.map.points_xyz.lengths(), minlength=len(MapFeatureKind)
    ).tolist()
    assert per_kind == [10135, 4182, 5279, 8, 16, 16, 0]
    assert sc.signals.valid.shape == (91, 12) and sc.signals.valid.all()
    assert sc.objects_of_interest.size == 0
    assert sc.tracks.heading[72, 10] == np.float32(-3.2712490558624268)


def test_scenario_input_facts(womd_dir: Path, scenario_input_path: Path) -> None:
    facts = _facts(womd_dir, "other_files.facts.json")["womd_scenario_input"]
    _check_facts(scenario_input_path, facts)
    sc = parse_scenario(next(iter_records(scenario_input_path)))
    assert sc.objects_of_interest.tolist() == [625, 2694]
    counts = np.bincount(sc.map.kinds, minlength=len(MapFeatureKind)).tolist()
    assert counts == [114, 12, 75, 4, 4, 6, 0]
    assert sc.signals.valid.shape == (91, 0)


def test_real_round_trip(one_scenario_path: Path, scenario_input_path: Path) -> None:
    for path in (one_scenario_path, scenario_input_path):
        data = next(iter_records(path))
        sc = parse_scenario(data)
        out = scenario_to_bytes(sc)
        assert_same(sc, parse_scenario(out))
        official = scenario_pb2.Scenario.FromString(data)
        official.DiscardUnknownFields()  # scenario_input holds an empty unknown field 3
        assert scenario_pb2.Scenario.FromString(out) == official
    # What golfer writes for the first file is byte-for-byte the original record.
    data = next(iter_records(one_scenario_path))
    assert scenario_to_bytes(parse_scenario(data)) == data
