"""The typed scenario validates shapes, dtypes and indices on build."""

from __future__ import annotations

import numpy as np
import pytest

from golfer.constants import MapFeatureKind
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


def test_map_csr_access() -> None:
    empty = MapFeatures.empty()
    pts = np.arange(15, dtype=np.float64).reshape(5, 3)
    m = MapFeatures(
        **{
            **empty.__dict__,
            "ids": np.array([7, 9], np.int64),
            "kinds": np.array([MapFeatureKind.LANE, MapFeatureKind.STOP_SIGN], np.int8),
            "types": np.zeros(2, np.int8),
            "point_offsets": np.array([0, 4, 5], np.int64),
            "points_xyz": pts,
            "speed_limit_mph": np.zeros(2, np.float32),
            "interpolating": np.zeros(2, bool),
            **{
                k: np.zeros(3, np.int64)
                for k in empty.__dict__
                if k.endswith("offsets") and k not in ("point_offsets", "neighbor_boundary_offsets")
            },
        }
    )
    assert np.array_equal(m.points(1), pts[4:5])
    assert np.array_equal(m.point_feature_index(), [0, 0, 0, 0, 1])
    with pytest.raises(DataError, match="point_offsets"):
        MapFeatures(**{**m.__dict__, "point_offsets": np.array([0, 6, 5], np.int64)})


def test_offsets_from_counts() -> None:
    from golfer.scenario import offsets_from_counts

    off = offsets_from_counts([2, 0, 3])
    assert off.dtype == np.int64 and off.tolist() == [0, 2, 2, 5]
    assert offsets_from_counts([]).tolist() == [0]
