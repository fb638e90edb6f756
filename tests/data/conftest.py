"""Hand-made scenarios for the feature tests (no file I/O needed)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest
from golfer_testing.maps import unconnected_map

from golfer.constants import MapFeatureKind
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals

ScenarioFactory = Callable[..., Scenario]


def make_tracks(
    xy: np.ndarray,
    heading: np.ndarray,
    *,
    types: Sequence[int] | None = None,
    valid: np.ndarray | None = None,
    ids: Sequence[int] | None = None,
) -> Tracks:
    """Tracks from (A, T, 2) positions and (A, T) headings; velocity from finite differences."""
    a, t = xy.shape[:2]
    vel = np.zeros_like(xy)
    vel[:, 1:] = (xy[:, 1:] - xy[:, :-1]) * 10.0
    vel[:, 0] = vel[:, 1] if t > 1 else 0.0
    f32 = np.float32
    return Tracks(
        ids=np.asarray(ids if ids is not None else np.arange(100, 100 + a), np.int64),
        object_types=np.asarray(types if types is not None else [1] * a, np.int8),
        x=xy[..., 0].astype(np.float64),
        y=xy[..., 1].astype(np.float64),
        z=np.zeros((a, t)),
        length=np.full((a, t), 4.5, f32),
        width=np.full((a, t), 2.0, f32),
        height=np.full((a, t), 1.5, f32),
        heading=heading.astype(f32),
        velocity_x=vel[..., 0].astype(f32),
        velocity_y=vel[..., 1].astype(f32),
        valid=np.ones((a, t), bool) if valid is None else valid.astype(bool),
    )


def make_map(
    polylines: Sequence[np.ndarray], kinds: Sequence[int], ids: Sequence[int]
) -> MapFeatures:
    """Map features from lists of (V, 2) points."""
    return unconnected_map(
        ids,
        kinds,
        [2 if k == MapFeatureKind.LANE else 1 for k in kinds],
        [np.c_[p, np.zeros(len(p))] for p in polylines],
        speed_limit_mph=[30.0 if k == MapFeatureKind.LANE else 0.0 for k in kinds],
    )


def straight_lane(start: tuple[float, float], direction: float, length: float) -> np.ndarray:
    """Points every 0.5 m along a straight line."""
    s = np.arange(0.0, length + 1e-9, 0.5)
    return np.c_[start[0] + s * np.cos(direction), start[1] + s * np.sin(direction)]


def default_scenario(
    num_steps: int = 91,
    *,
    with_map: bool = True,
    tracks_to_predict: Sequence[int] = (0, 1),
) -> Scenario:
    """Three vehicles driving along +x/+y lanes and one pedestrian; a signal on lane 7."""
    t = np.arange(num_steps) * 0.1
    a_xy = np.stack(
        [
            np.c_[10.0 + 0.0 * t, 5.0 + 8.0 * (t - 1.0)],  # 0: heading +90 deg through (10, 5)
            np.c_[-20.0 + 10.0 * t, 0.0 * t],  # 1: along +x
            np.c_[40.0 + 5.0 * t, 30.0 + 0.0 * t],  # 2: SDC, along +x
            np.c_[3.0 + 1.0 * t, -4.0 + 0.0 * t],  # 3: pedestrian
        ]
    )
    heading = np.stack(
        [
            np.full(num_steps, np.pi / 2),
            np.zeros(num_steps),
            np.zeros(num_steps),
            np.zeros(num_steps),
        ]
    )
    tracks = make_tracks(a_xy, heading, types=[1, 1, 1, 2])
    if with_map:
        m = make_map(
            [
                straight_lane((10.0, -30.0), np.pi / 2, 60.0),
                straight_lane((-40.0, 0.0), 0.0, 80.0),
                np.array([[5.0, 5.0], [7.0, 5.0], [7.0, 7.0], [5.0, 7.0]]),
                np.array([[12.0, 12.0]]),
            ],
            [
                MapFeatureKind.LANE,
                MapFeatureKind.LANE,
                MapFeatureKind.CROSSWALK,
                MapFeatureKind.STOP_SIGN,
            ],
            [7, 8, 9, 10],
        )
    else:
        m = MapFeatures.empty()
    signals = TrafficSignals(
        lane_ids=np.full((num_steps, 1), 7, np.int64),
        states=np.full((num_steps, 1), 6, np.int8),
        stop_points_xyz=np.zeros((num_steps, 1, 3)),
        valid=np.ones((num_steps, 1), bool),
    )
    return Scenario(
        scenario_id="handmade",
        timestamps_seconds=t,
        current_time_index=10,
        sdc_track_index=2,
        tracks=tracks,
        tracks_to_predict=np.asarray(tracks_to_predict, np.int64),
        tracks_to_predict_difficulty=np.zeros(len(tracks_to_predict), np.int8),
        objects_of_interest=np.zeros(0, np.int64),
        map=m,
        signals=signals,
    )


@pytest.fixture
def scenario() -> Scenario:
    return default_scenario()


@pytest.fixture
def scenario_factory() -> ScenarioFactory:
    return default_scenario
