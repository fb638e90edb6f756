"""Helpers for the I/O tests: a hand-made Scenario proto using every field, array equality."""

from __future__ import annotations

from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

from golfer.io.protos import scenario_pb2
from golfer.scenario import Scenario


def assert_same(a: Any, b: Any, where: str = "scenario") -> None:
    """Recursive equality of dataclasses of arrays: same dtypes, shapes and values (bitwise)."""
    if is_dataclass(a):
        assert type(a) is type(b), where
        for f in fields(a):
            assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray), where
        assert a.dtype == b.dtype, f"{where}: {a.dtype} != {b.dtype}"
        assert a.shape == b.shape, f"{where}: {a.shape} != {b.shape}"
        assert a.tobytes() == b.tobytes(), f"{where}: values differ"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def _point(msg: Any, x: float, y: float, z: float) -> None:
    msg.x, msg.y, msg.z = x, y, z


def _neighbor(
    container: Any, row: tuple[int, int, int, int, int], boundaries: list[tuple[int, ...]]
) -> None:
    """Add a LaneNeighbor (feature id, self start/end, neighbour start/end) and its boundaries."""
    names = ("self_start_index", "self_end_index", "neighbor_start_index", "neighbor_end_index")
    nb = container.add(feature_id=row[0], **dict(zip(names, row[1:])))
    for start, end, feature_id, kind in boundaries:
        nb.boundaries.add(
            lane_start_index=start,
            lane_end_index=end,
            boundary_feature_id=feature_id,
            boundary_type=kind,
        )


def full_proto() -> scenario_pb2.Scenario:
    """A small Scenario with every field golfer models, including the rarely used ones."""
    s = scenario_pb2.Scenario(scenario_id="hand-made", current_time_index=1, sdc_track_index=1)
    s.timestamps_seconds.extend([0.0, 0.1, 0.2])
    for track_id, object_type in ((7, 1), (9, 2), (11, 4)):
        track = s.tracks.add(id=track_id, object_type=object_type)
        for step in range(3):
            valid = not (track_id == 11 and step == 0)
            st = track.states.add(center_z=0.25 * step, valid=valid)
            if valid or step == 2:
                st.center_x, st.center_y = 10.0 * track_id + step, -5.0 + step
                st.length, st.width, st.height = 4.5, 1.75, 1.5
                st.heading = -3.2 + step  # outside [-pi, pi) on purpose
                st.velocity_x, st.velocity_y = 1.5, -0.5
    lane = s.map_features.add(id=100).lane
    lane.speed_limit_mph = 25.0
    lane.type = 2
    lane.interpolating = True
    for i in range(4):
        _point(lane.polyline.add(), float(i), 0.5 * i, 0.1)
    lane.entry_lanes.extend([101])
    lane.exit_lanes.extend([101, 102])
    lane.left_boundaries.add(
        lane_start_index=0, lane_end_index=3, boundary_feature_id=200, boundary_type=6
    )
    lane.right_boundaries.add(
        lane_start_index=0, lane_end_index=1, boundary_feature_id=201, boundary_type=0
    )
    lane.right_boundaries.add(
        lane_start_index=1, lane_end_index=3, boundary_feature_id=200, boundary_type=1
    )
    _neighbor(lane.left_neighbors, (101, 0, 3, 1, 4), [(0, 2, 200, 1), (2, 3, 200, 2)])
    _neighbor(lane.right_neighbors, (102, 1, 2, 0, 1), [(1, 2, 201, 3)])
    lane2 = s.map_features.add(id=101).lane
    lane2.speed_limit_mph = 0.0
    lane2.type = 3
    _point(lane2.polyline.add(), 5.0, 5.0, 0.0)
    road_line = s.map_features.add(id=200).road_line
    road_line.type = 7
    for i in range(3):
        _point(road_line.polyline.add(), float(i), 1.0, 0.0)
    road_edge = s.map_features.add(id=201).road_edge
    road_edge.type = 2
    for i in range(2):
        _point(road_edge.polyline.add(), float(i), -1.0, 0.0)
    sign = s.map_features.add(id=300).stop_sign
    sign.lane.extend([100, 101])
    _point(sign.position, 3.0, 0.0, 0.0)
    for fid, kind in ((400, "crosswalk"), (401, "speed_bump"), (402, "driveway")):
        polygon = getattr(s.map_features.add(id=fid), kind).polygon
        for x, y in ((0, 0), (1, 0), (1, 1), (0, 1)):
            _point(polygon.add(), x + fid, float(y), 0.0)
    for step in range(3):
        dyn = s.dynamic_map_states.add()
        for lane_id in range(step):  # 0, 1, 2 lane states: padding in the typed form
            ls = dyn.lane_states.add(lane=100 + lane_id, state=4 + step)
            _point(ls.stop_point, 1.0 * lane_id, 2.0, 0.5)
    s.tracks_to_predict.add(track_index=2, difficulty=2)
    s.tracks_to_predict.add(track_index=0, difficulty=0)
    s.objects_of_interest.extend([7, 11])
    return s


def roundtrip(scenario: Scenario) -> Scenario:
    from golfer.io import parse_scenario, scenario_to_bytes

    return parse_scenario(scenario_to_bytes(scenario))
