"""The typed scenario validates shapes, dtypes and indices on build."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from golfer_testing.maps import unconnected_map

from golfer.constants import MapFeatureKind
from golfer.csr import RaggedArray
from golfer.errors import DataError
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals


def tracks(a: int = 3, t: int = 91) -> Tracks:
    f64 = np.zeros((a, t), np.float64)
    f32 = np.zeros((a, t), np.float32)
    return Tracks(
        ids=np.arange(a, dtype=np.int64) + 100,
        object_types=np.ones(a, np.int8),
        x=f64,
        y=f64.copy(),
        z=f64.copy(),
        length=f32,
        width=f32.copy(),
        height=f32.copy(),
        heading=f32.copy(),
        velocity_x=f32.copy(),
        velocity_y=f32.copy(),
        valid=np.ones((a, t), bool),
    )


def scenario(**overrides: object) -> Scenario:
    kwargs: dict[str, object] = dict(
        scenario_id="abc",
        timestamps_seconds=np.arange(91) * 0.1,
        current_time_index=10,
        sdc_track_index=2,
        tracks=tracks(),
        tracks_to_predict=np.array([0, 1], np.int64),
        tracks_to_predict_difficulty=np.array([1, 2], np.int8),
        objects_of_interest=np.zeros(0, np.int64),
        map=MapFeatures.empty(),
        signals=TrafficSignals.empty(91),
    )
    kwargs.update(overrides)
    return Scenario(**kwargs)  # type: ignore[arg-type]


def test_valid_scenario_and_lookups() -> None:
    s = scenario()
    assert s.num_steps == 91
    assert s.sdc_track_id == 102
    assert s.track_index(101) == 1
    with pytest.raises(DataError, match="no track with id 7"):
        s.track_index(7)


def test_bad_indices_and_shapes() -> None:
    with pytest.raises(DataError, match="sdc_track_index"):
        scenario(sdc_track_index=3)
    with pytest.raises(DataError, match="tracks_to_predict"):
        scenario(
            tracks_to_predict=np.array([5], np.int64),
            tracks_to_predict_difficulty=np.zeros(1, np.int8),
        )
    with pytest.raises(DataError, match="steps"):
        scenario(timestamps_seconds=np.arange(11) * 0.1)
    with pytest.raises(DataError, match=r"tracks\.x: expected dtype"):
        t = tracks()
        Tracks(**{**t.__dict__, "x": t.x.astype(np.float32)})
    with pytest.raises(DataError, match="unique"):
        t = tracks()
        Tracks(**{**t.__dict__, "ids": np.zeros(3, np.int64)})


def test_map_features_are_ragged_rows() -> None:
    pts = np.arange(15, dtype=np.float64).reshape(5, 3)
    m = unconnected_map(
        [7, 9], [MapFeatureKind.LANE, MapFeatureKind.STOP_SIGN], [0, 0], [pts[:4], pts[4:]]
    )
    assert np.array_equal(m.points_xyz[1], pts[4:5])
    assert np.array_equal(m.points_xyz.row_index(), [0, 0, 0, 0, 1])
    with pytest.raises(DataError, match=r"map\.points_xyz: expected 2 rows, got 1"):
        dataclasses.replace(m, points_xyz=RaggedArray.from_counts([5], pts))
    with pytest.raises(DataError, match=r"map\.points_xyz values: expected dtype float64"):
        dataclasses.replace(m, points_xyz=m.points_xyz.with_values(pts.astype(np.float32)))
    with pytest.raises(DataError, match=r"map\.left_boundaries values: expected shape \(None, 4\)"):
        dataclasses.replace(m, left_boundaries=RaggedArray.empty(2, (5,)))
    with pytest.raises(DataError, match=r"map\.neighbor_boundaries: expected 0 rows, got 2"):
        dataclasses.replace(m, neighbor_boundaries=RaggedArray.empty(2, (4,)))
    with pytest.raises(DataError, match=r"map\.entry_lane_ids: expected a RaggedArray"):
        dataclasses.replace(m, entry_lane_ids=np.zeros(0, np.int64))


def test_empty_map() -> None:
    m = MapFeatures.empty()
    assert m.num_features == 0 and m.points_xyz.values.shape == (0, 3)
    assert m.left_neighbors.values.shape == (0, 5) and m.neighbor_boundaries.num_rows == 0


# --- value validation (issue 17, point 5) -------------------------------------------------


def _with_track_value(name: str, value: float, a: int = 1, t: int = 5) -> Scenario:
    tr = tracks()
    getattr(tr, name)[a, t] = value
    return scenario(tracks=tr)


def test_a_plain_scenario_is_valid() -> None:
    from golfer.scenario import scenario_problem

    assert scenario_problem(scenario()) is None


@pytest.mark.parametrize(
    ("name", "value", "expect"),
    [
        ("x", np.nan, "track 1 (id 101), step 5: x is nan"),
        ("y", np.inf, "y is inf"),
        ("z", 1e308, "z is 1e+308"),
        ("x", 2e7, "x is 2"),
        ("length", -1.0, "length is -1.0"),
        ("width", np.nan, "width is nan"),
        ("height", 5e3, "height is 5000"),
        ("velocity_x", np.inf, "velocity_x is inf"),
        ("heading", np.nan, "heading is nan"),
    ],
)
def test_absurd_values_at_valid_states_are_named(name: str, value: float, expect: str) -> None:
    from golfer.scenario import validate_scenario

    with pytest.raises(DataError, match="scenario abc: invalid: ") as info:
        validate_scenario(_with_track_value(name, value))
    assert expect in str(info.value)


def test_values_at_invalid_states_are_not_looked_at() -> None:
    from golfer.scenario import scenario_problem

    tr = tracks()
    tr.x[1, 5] = np.nan
    tr.length[1, 5] = -1.0
    tr.valid[1, 5] = False
    assert scenario_problem(scenario(tracks=tr)) is None


def test_other_invalid_fields_are_named() -> None:
    from golfer.scenario import scenario_problem

    ts = np.arange(91) * 0.1
    ts[3] = np.nan
    assert scenario_problem(scenario(timestamps_seconds=ts)) == "timestamp 3 is nan"
    ts = np.arange(91) * 0.1
    ts[4] = ts[3]
    assert "do not increase at step 4" in str(scenario_problem(scenario(timestamps_seconds=ts)))
    dup = scenario(
        tracks_to_predict=np.array([1, 1], np.int64),
        tracks_to_predict_difficulty=np.array([1, 1], np.int8),
    )
    assert scenario_problem(dup) == "tracks_to_predict names track 1 (id 101) twice"
    tr = tracks()
    tr.object_types[2] = 9
    assert "track 2 (id 102): object type 9 is unknown" in str(
        scenario_problem(scenario(tracks=tr))
    )
    hard = scenario(tracks_to_predict_difficulty=np.array([1, 7], np.int8))
    assert "difficulty 7" in str(scenario_problem(hard))


def _map(ids: list[int], points: np.ndarray) -> MapFeatures:
    """Road edges with ``points`` shared out evenly."""
    f = len(ids)
    offsets = np.linspace(0, len(points), f + 1).astype(np.int64)
    parts = [points[offsets[i] : offsets[i + 1]] for i in range(f)]
    return unconnected_map(ids, [MapFeatureKind.ROAD_EDGE] * f, [1] * f, parts)


def test_map_problems_name_the_feature_and_point() -> None:
    from golfer.scenario import scenario_problem

    points = np.zeros((4, 3))
    assert scenario_problem(scenario(map=_map([5, 6], points))) is None
    assert scenario_problem(scenario(map=_map([5, 5], points))) == "map feature id 5 occurs 2 times"
    points[3, 1] = np.nan
    problem = scenario_problem(scenario(map=_map([5, 6], points)))
    assert problem is not None and problem.startswith("map feature 1 (id 6), point 1: y is nan")


def test_reading_refuses_an_invalid_scenario_naming_file_and_record(tmp_path: object) -> None:
    from pathlib import Path

    from golfer.errors import RecordError
    from golfer.io import read_scenarios, write_scenarios

    path = Path(str(tmp_path)) / "s.tfrecord"
    write_scenarios(path, [scenario(), _with_track_value("x", np.nan)])
    with pytest.raises(RecordError, match=r"s.tfrecord, record 1: scenario abc: invalid: track 1"):
        list(read_scenarios(path))
    from golfer.io import ReadStats

    stats = ReadStats()
    assert len(list(read_scenarios(path, skip_corrupt=True, stats=stats))) == 1
    assert stats.skipped == 1
