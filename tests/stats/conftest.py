"""Hand-made scenarios whose statistics can be worked out by hand."""

from __future__ import annotations

import numpy as np
from golfer_testing.maps import unconnected_map

from golfer.constants import MapFeatureKind, ObjectType, SignalState
from golfer.scenario import Scenario, Tracks, TrafficSignals


def tracks_from(
    xy: np.ndarray, heading: np.ndarray, valid: np.ndarray, types: list[int], velocity: np.ndarray
) -> Tracks:
    """Tracks from (A, T, 2) positions and velocities, (A, T) headings and valid masks."""
    a, t = valid.shape
    f32 = np.float32
    return Tracks(
        ids=np.arange(a, dtype=np.int64),
        object_types=np.asarray(types, np.int8),
        x=xy[..., 0].astype(np.float64),
        y=xy[..., 1].astype(np.float64),
        z=np.zeros((a, t)),
        length=np.full((a, t), 4.0, f32),
        width=np.full((a, t), 2.0, f32),
        height=np.full((a, t), 1.5, f32),
        heading=heading.astype(f32),
        velocity_x=velocity[..., 0].astype(f32),
        velocity_y=velocity[..., 1].astype(f32),
        valid=valid,
    )


def two_car_scenario() -> Scenario:
    """Car 0 drives +x at 10 m/s from (0, 0); car 1 stands at (30, 0); a pedestrian at (0, 50)
    is valid only at steps 20-40. Car 0 is the target; one 10 m lane; one green signal."""
    t = 91
    time = np.arange(t) * 0.1
    xy = np.zeros((3, t, 2))
    xy[0, :, 0] = 10.0 * (time - 1.0)
    xy[1, :, 0] = 30.0
    xy[2, :, 1] = 50.0
    velocity = np.zeros((3, t, 2))
    velocity[0, :, 0] = 10.0
    valid = np.ones((3, t), bool)
    valid[2] = False
    valid[2, 20:41] = True
    types = [ObjectType.VEHICLE, ObjectType.VEHICLE, ObjectType.PEDESTRIAN]
    tracks = tracks_from(xy, np.zeros((3, t)), valid, types, velocity)
    lane = np.array([[0.0, 0.0, 0.0], [6.0, 0.0, 0.0], [6.0, 8.0, 0.0]])  # 14 m
    stop = np.array([[6.0, 8.0, 0.0]])
    road = unconnected_map(
        [0, 1], [MapFeatureKind.LANE, MapFeatureKind.STOP_SIGN], [2, 0], [lane, stop]
    )
    signals = TrafficSignals(
        lane_ids=np.zeros((t, 1), np.int64),
        states=np.full((t, 1), SignalState.GO, np.int8),
        stop_points_xyz=np.zeros((t, 1, 3)),
        valid=np.ones((t, 1), bool),
    )
    return Scenario(
        scenario_id="two-cars",
        timestamps_seconds=time,
        current_time_index=10,
        sdc_track_index=1,
        tracks=tracks,
        tracks_to_predict=np.array([0], np.int64),
        tracks_to_predict_difficulty=np.zeros(1, np.int8),
        objects_of_interest=np.zeros(0, np.int64),
        map=road,
        signals=signals,
    )
