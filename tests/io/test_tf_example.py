"""WOMD tf.Example records as scenarios: the real file against its facts, hand-built records."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from golfer.constants import MapFeatureKind, RoadEdgeType, RoadLineType
from golfer.errors import DataError
from golfer.io import is_tf_example, iter_records, parse_record, parse_tf_example
from golfer.io.protos import example_pb2

PARTS = {"past": 2, "current": 1, "future": 2}
"""Steps of each time part of the hand-built records (T = 5; the real layout has 10, 1, 80)."""


def _feature(values: list[Any] | np.ndarray, kind: str) -> example_pb2.Feature:
    flat = np.asarray(values).ravel().tolist()
    if kind == "int":
        flat = [int(v) for v in flat]
    if kind == "float":
        return example_pb2.Feature(float_list=example_pb2.FloatList(value=flat))
    if kind == "int":
        return example_pb2.Feature(int64_list=example_pb2.Int64List(value=flat))
    return example_pb2.Feature(bytes_list=example_pb2.BytesList(value=flat))


def _record(**changes: Any) -> dict[str, example_pb2.Feature]:
    """Features of a two-slot scene (the second slot padding), five roadgraph samples of three
    features, one signal slot; ``changes`` replace features (None removes one)."""
    slots = 2
    f: dict[str, example_pb2.Feature] = {
        "scenario/id": _feature([b"hand-made"], "bytes"),
        "state/id": _feature([5.0, -1.0], "float"),
        "state/type": _feature([1.0, -1.0], "float"),
        "state/is_sdc": _feature([1, 0], "int"),
        "state/tracks_to_predict": _feature([1, 0], "int"),
        "state/objects_of_interest": _feature([1, 0], "int"),
        "state/difficulty_level": _feature([2, 0], "int"),
        "roadgraph_samples/id": _feature([[7], [7], [3], [7], [9]], "int"),
        "roadgraph_samples/type": _feature([[2], [2], [6], [2], [16]], "int"),
        "roadgraph_samples/valid": _feature([[1], [1], [1], [1], [0]], "int"),
        "roadgraph_samples/xyz": _feature(np.arange(15, dtype=float).reshape(5, 3), "float"),
    }
    start = 0
    for part, n in PARTS.items():
        step = np.arange(start, start + n)
        start += n
        moving = np.stack([step * 1.5, -np.ones(n)])  # the padding slot holds -1
        for name in ("x", "y", "z", "bbox_yaw", "velocity_x", "velocity_y"):
            f[f"state/{part}/{name}"] = _feature(moving, "float")
        for name in ("length", "width", "height"):
            f[f"state/{part}/{name}"] = _feature(np.stack([np.full(n, 2.0), -np.ones(n)]), "float")
        f[f"state/{part}/valid"] = _feature(np.stack([np.ones(n), np.zeros(n)]), "int")
        micros = np.stack([step * 100_000, -np.ones(n)])
        f[f"state/{part}/timestamp_micros"] = _feature(micros, "int")
        for name, value in (("id", 7), ("state", 4), ("valid", 1)):
            f[f"traffic_light_state/{part}/{name}"] = _feature(np.full((n, 1), value), "int")
        for name in ("x", "y", "z"):
            f[f"traffic_light_state/{part}/{name}"] = _feature(np.ones((n, 1)), "float")
    assert len(f["state/id"].float_list.value) == slots
    for key, value in changes.items():
        key = key.replace("__", "/")
        if value is None:
            f.pop(key)
        else:
            f[key] = value
    return f


def _bytes(features: dict[str, example_pb2.Feature]) -> bytes:
    return example_pb2.Example(features=example_pb2.Features(feature=features)).SerializeToString()


def test_the_real_tf_example_matches_its_facts(one_example_path: Path, womd_dir: Path) -> None:
    facts = json.loads((womd_dir / "other_files.facts.json").read_text())["motion_data_one_example"]
    (data,) = list(iter_records(one_example_path))
    assert is_tf_example(data)
    s = parse_tf_example(data)
    t = s.tracks
    assert s.scenario_id == facts["scenario_id"]
    assert (t.num_tracks, t.num_steps) == (facts["agent_slots"], facts["timestamps_per_agent"])
    assert s.current_time_index == facts["current_time_index"]
    counts = {str(k): int(v) for k, v in enumerate(np.bincount(t.object_types)) if v}
    assert counts == facts["agent_type_counts"]
    assert int(t.valid[:, s.current_time_index].sum()) == facts["num_agents_valid_at_current"]
    assert s.sdc_track_index == facts["sdc_slot"] and s.sdc_track_id == facts["sdc_id"]
    assert t.ids[s.tracks_to_predict].tolist() == facts["tracks_to_predict_ids"]
    assert t.object_types[s.tracks_to_predict].tolist() == facts["tracks_to_predict_types"]
    assert s.objects_of_interest.tolist() == facts["objects_of_interest_ids"]
    assert s.map.num_features == facts["roadgraph_unique_ids"]
    assert len(s.map.points_xyz.values) == facts["roadgraph_samples_valid"]
    # Every one of the 20,000 sample slots holds a point: the map was likely cut to fit.
    assert facts["roadgraph_samples_valid"] == facts["roadgraph_samples"]
    assert s.metadata == {"source": "tf.Example", "map_may_be_cut": "true"}
    lights = int(s.signals.valid[s.current_time_index].sum())
    assert lights == facts["traffic_lights_valid_at_current"]
    assert np.all(np.diff(s.timestamps_seconds) > 0)


def test_a_hand_built_record_reads_as_its_scene() -> None:
    s = parse_tf_example(_bytes(_record()))
    assert s.scenario_id == "hand-made" and s.metadata == {"source": "tf.Example"}
    # The padding slot (id -1, never valid) is left out; the time parts join in order.
    assert s.tracks.ids.tolist() == [5] and s.tracks.num_steps == 5
    assert s.tracks.x[0].tolist() == [0.0, 1.5, 3.0, 4.5, 6.0]
    assert s.current_time_index == PARTS["past"]
    assert s.timestamps_seconds.tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4])
    assert s.tracks_to_predict.tolist() == [0] and s.tracks_to_predict_difficulty.tolist() == [2]
    assert s.objects_of_interest.tolist() == [5]
    # Samples of id 7 (two, then one after id 3) make one lane; the invalid sample is dropped.
    m = s.map
    assert m.ids.tolist() == [7, 3]
    assert m.kinds.tolist() == [MapFeatureKind.LANE, MapFeatureKind.ROAD_LINE]
    assert m.types.tolist() == [2, RoadLineType.BROKEN_SINGLE_WHITE]
    assert m.points_xyz[0][:, 0].tolist() == [0.0, 3.0, 9.0]
    assert m.points_xyz[1][:, 0].tolist() == [6.0]
    assert s.signals.valid.shape == (5, 1) and set(s.signals.states.ravel().tolist()) == {4}
    assert parse_record(_bytes(_record())).scenario_id == "hand-made"


def test_road_edge_codes_and_an_unknown_code() -> None:
    valid = _feature([[1]] * 5, "int")
    s = parse_tf_example(_bytes(_record(roadgraph_samples__valid=valid)))
    assert s.map.types[s.map.ids == 9].tolist() == [RoadEdgeType.MEDIAN]
    assert s.metadata["map_may_be_cut"] == "true"  # every sample slot used
    codes = _feature([[2], [2], [4], [2], [16]], "int")
    with pytest.raises(DataError, match="roadgraph type 4 is not a WOMD roadgraph type"):
        parse_tf_example(_bytes(_record(roadgraph_samples__type=codes)))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"state/current/x": None}, "feature 'state/current/x' missing"),
        ({"state/type": _feature([1, 2], "int")}, "'state/type' is not a float_list"),
        ({"state/is_sdc": _feature([0, 0], "int")}, "0 agents marked is_sdc"),
        ({"state/tracks_to_predict": _feature([1], "int")}, "has 1 values, expected 2"),
        ({"state/current/valid": _feature([[0], [0]], "int")}, "no valid state at step 2"),
    ],
)
def test_bad_records_name_the_feature(changes: dict[str, Any], message: str) -> None:
    features = _record()
    features.update(changes)
    for key in [k for k, v in changes.items() if v is None]:
        features.pop(key)
    with pytest.raises(DataError, match=message):
        parse_tf_example(_bytes(features))


def test_other_records_are_not_womd_tf_examples(not_a_scenario_record: bytes) -> None:
    assert not is_tf_example(not_a_scenario_record)
    assert not is_tf_example(b"\xff\xff")
    with pytest.raises(DataError, match="not a Scenario"):
        parse_record(not_a_scenario_record)


def test_mutated_real_records_give_typed_errors_or_valid_scenarios(one_example_path: Path) -> None:
    """Random byte damage to the real record: a one-line DataError or a valid scenario, never
    another exception (the framing's checksums aside, which catch damage before parsing)."""
    from golfer.errors import GolferError
    from golfer.scenario import scenario_problem

    (data,) = list(iter_records(one_example_path))
    rng = np.random.default_rng(0)
    outcomes = {"accepted": 0, "error": 0}
    for _ in range(60):
        damaged = bytearray(data)
        if rng.random() < 0.3:
            damaged = damaged[: int(rng.integers(1, len(damaged)))]
        for at in rng.integers(0, len(damaged), size=int(rng.integers(1, 8))):
            damaged[at] = int(rng.integers(0, 256))
        try:
            scenario = parse_record(bytes(damaged))
        except GolferError as exc:
            assert "\n" not in str(exc)
            outcomes["error"] += 1
        else:
            assert scenario_problem(scenario) is None
            outcomes["accepted"] += 1
    assert outcomes["error"] > 0 and outcomes["accepted"] > 0


def test_hostile_values_are_caught_at_valid_states() -> None:
    x = _feature([[1e39, 1.0], [-1.0, -1.0]], "float")  # overflows float32: inf
    with pytest.raises(DataError, match="x is inf at a valid state"):
        parse_tf_example(_bytes(_record(state__past__x=x)))
    yaw = _feature([[float("nan"), 0.0], [-1.0, -1.0]], "float")
    with pytest.raises(DataError, match="heading is nan"):
        parse_tf_example(_bytes(_record(state__past__bbox_yaw=yaw)))
