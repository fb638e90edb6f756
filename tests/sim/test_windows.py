from __future__ import annotations

import dataclasses

import numpy as np
from golfer_testing.maps import unconnected_map
from golfer_testing.roads import bare_road

from golfer.constants import (
    MAX_PREDICTION_AGENTS,
    NUM_STEPS,
    Difficulty,
    MapFeatureKind,
    ObjectType,
)
from golfer.csr import RaggedArray
from golfer.scenario import MapFeatures, Scenario
from golfer.sim.engine import Recording
from golfer.sim.parking import StaticObjects
from golfer.sim.perception import VELOCITY_NOISE_MPS
from golfer.sim.traffic import KIND_INDEX
from golfer.sim.windows import (
    STATIC_FIRST_ID,
    TARGET_DRAW_P,
    WindowStats,
    _listed,
    clip_map,
    crop_map,
    cut_window,
)


def _lanes_map(centres_x: list[float]) -> MapFeatures:
    """Short eastward lanes starting at each x; lane i exits into lane i + 1."""
    n = len(centres_x)
    exits = [[i + 1] if i + 1 < n else [] for i in range(n)]
    entries = [[i - 1] if i > 0 else [] for i in range(n)]
    lanes = unconnected_map(
        ids=range(n),
        kinds=[MapFeatureKind.LANE] * n,
        types=[2] * n,
        points=[np.array([[c, 0.0, 0.0], [c + 1.0, 0.0, 0.0]]) for c in centres_x],
        speed_limit_mph=[25.0] * n,
    )
    return dataclasses.replace(
        lanes,
        entry_lane_ids=RaggedArray.from_rows(entries, np.int64),
        exit_lane_ids=RaggedArray.from_rows(exits, np.int64),
    )


def test_crop_map_keeps_near_features_and_only_their_ids() -> None:
    m = _lanes_map([0.0, 10.0, 100.0])
    cropped, kept = crop_map(m, np.array([[5.0, 0.0]]), 6.0)
    np.testing.assert_array_equal(kept, [True, True, False])
    np.testing.assert_array_equal(cropped.ids, [0, 1])
    # Lane 1 exited into the dropped lane 2: that id is gone from its list.
    np.testing.assert_array_equal(cropped.exit_lane_ids.offsets, [0, 1, 1])
    np.testing.assert_array_equal(cropped.exit_lane_ids.values, [1])
    np.testing.assert_array_equal(cropped.entry_lane_ids.values, [0])
    assert cropped.points_xyz.values.shape == (4, 3)


def _two_lanes_and_a_sign() -> MapFeatures:
    """Lanes 7 and 9 side by side along x = 0..10 (1 m apart, y = 0 and 3), each the other's
    neighbour over its whole length with road line 8 between; stop sign 5 at x = 20."""
    xs = np.arange(11.0)
    lane = [np.stack([xs, np.full(11, y), np.zeros(11)], axis=1) for y in (0.0, 1.5, 3.0)]
    m = unconnected_map(
        ids=[7, 8, 9, 5],
        kinds=[
            MapFeatureKind.LANE,
            MapFeatureKind.ROAD_LINE,
            MapFeatureKind.LANE,
            MapFeatureKind.STOP_SIGN,
        ],
        types=[2, 6, 2, 0],
        points=[*lane, np.array([[20.0, 0.0, 0.0]])],
    )
    whole = [(0, 10, 8, 6)]
    return dataclasses.replace(
        m,
        left_boundaries=RaggedArray.from_rows([whole, [], [], []], np.int64, (4,)),
        right_boundaries=RaggedArray.from_rows([[], [], whole, []], np.int64, (4,)),
        left_neighbors=RaggedArray.from_rows([[(9, 0, 10, 0, 10)], [], [], []], np.int64, (5,)),
        right_neighbors=RaggedArray.from_rows([[], [], [(7, 0, 10, 0, 10)], []], np.int64, (5,)),
        neighbor_boundaries=RaggedArray.from_rows([whole, whole], np.int64, (4,)),
    )


def test_clip_map_cuts_polylines_to_the_box_and_moves_their_indices() -> None:
    m = _two_lanes_and_a_sign()
    # Points 3..7 lie inside; one more each side reaches the box's edge: 2..8, 7 points.
    out = clip_map(m, np.array([2.5, -1.0]), np.array([7.5, 4.0]))
    np.testing.assert_array_equal(out.ids, [7, 8, 9, 5])
    np.testing.assert_array_equal(out.points_xyz.lengths(), [7, 7, 7, 1])
    np.testing.assert_array_equal(out.points_xyz[0][:, 0], np.arange(2.0, 9.0))
    np.testing.assert_array_equal(out.points_xyz[3], [[20.0, 0.0, 0.0]])  # a sign stays whole
    np.testing.assert_array_equal(out.left_boundaries.values, [[0, 6, 8, 6]])
    np.testing.assert_array_equal(out.right_boundaries.offsets, [0, 0, 0, 1, 1])
    np.testing.assert_array_equal(out.left_neighbors.values, [[9, 0, 6, 0, 6]])
    np.testing.assert_array_equal(out.right_neighbors.values, [[7, 0, 6, 0, 6]])
    np.testing.assert_array_equal(out.neighbor_boundaries.values, [[0, 6, 8, 6]] * 2)


def test_clip_map_drops_rows_outside_and_keeps_a_polyline_never_inside() -> None:
    m = _two_lanes_and_a_sign()
    # Lane 7's boundary covers only points 0..2 and its neighbour row 0..2 of both lanes.
    m = dataclasses.replace(
        m,
        left_boundaries=RaggedArray.from_rows([[(0, 2, 8, 6)], [], [], []], np.int64, (4,)),
        left_neighbors=RaggedArray.from_rows([[(9, 0, 2, 0, 2)], [], [], []], np.int64, (5,)),
    )
    # A box over x 6.5..12 and y -1..1 holds lane 7's points 7..10 only (6..10 kept).
    out = clip_map(m, np.array([6.5, -1.0]), np.array([12.0, 1.0]))
    np.testing.assert_array_equal(out.points_xyz.lengths(), [5, 11, 11, 1])
    assert out.left_boundaries.values.shape == (0, 4)
    assert out.left_neighbors.values.shape == (0, 5)
    # Lane 9's neighbour row survives (lane 9 is whole), lane 7's side of it moved: 6..10 -> 0..4.
    np.testing.assert_array_equal(out.right_neighbors.values, [[7, 0, 10, 0, 4]])
    np.testing.assert_array_equal(out.neighbor_boundaries.offsets, [0, 1])
    np.testing.assert_array_equal(out.neighbor_boundaries.values, [[0, 10, 8, 6]])


def _recording(steps: int) -> Recording:
    """A car driving east at 10 m/s (the only SDC candidate) and a car turning left."""
    t = np.arange(steps) * 0.1
    # Object 0: straight east. Object 1: east then north along a quarter circle of radius 10 m.
    theta = np.clip((t - 2.0) / 4.0, 0.0, 1.0) * (np.pi / 2)
    x1 = 20.0 + 10.0 * np.sin(theta)
    y1 = 10.0 - 10.0 * np.cos(theta)
    rows = 2 * steps
    obj = np.tile([0, 1], steps)
    return Recording(
        step_offsets=np.arange(0, rows + 1, 2, dtype=np.int64),
        obj=obj.astype(np.int64),
        x=np.stack([10.0 * t, x1], 1).ravel(),
        y=np.stack([np.zeros(steps), y1], 1).ravel(),
        heading=np.stack([np.zeros(steps), theta], 1).ravel().astype(np.float32),
        speed=np.full(rows, 10.0, np.float32),
        lane=np.full(rows, -1, np.int64),
        edge=np.full(rows, -1, np.int64),
        kind=np.array([KIND_INDEX["car"], KIND_INDEX["bike"]], dtype=np.int64),
        signals=np.zeros((steps, 0), np.int8),
    )


def _cut(
    rec: Recording, start: int = 0, *, history_only: bool = False
) -> tuple[Scenario, WindowStats] | None:
    rng = np.random.default_rng(0)
    return cut_window(rec, bare_road(), start, rng, scenario_id="s", history_only=history_only)


def test_cut_window_picks_sdc_and_turning_target() -> None:
    cut = _cut(_recording(NUM_STEPS))
    assert cut is not None
    scenario, stats = cut
    assert scenario.num_steps == NUM_STEPS and scenario.current_time_index == 10
    assert scenario.sdc_track_id == 0
    assert scenario.tracks.ids[scenario.tracks_to_predict].tolist() == [1]
    assert scenario.tracks_to_predict_difficulty.tolist() == [Difficulty.LEVEL_2]
    assert scenario.tracks.object_types.tolist() == [ObjectType.VEHICLE, ObjectType.CYCLIST]
    assert stats.targets_turning == 1 and stats.targets == 1
    # Velocity follows the heading, turning north from 2 s to 6 s (up to perception noise,
    # 5 sigma; at the last perceived step, as the track may drop out); the SDC's own track is
    # exact.
    i = scenario.track_index(1)
    last = int(np.flatnonzero(scenario.tracks.valid[i])[-1])
    assert last >= 40
    theta = np.clip((last * 0.1 - 2.0) / 4.0, 0.0, 1.0) * (np.pi / 2)
    atol = 5 * VELOCITY_NOISE_MPS[ObjectType.CYCLIST]
    np.testing.assert_allclose(scenario.tracks.velocity_y[i, last], 10.0 * np.sin(theta), atol=atol)
    np.testing.assert_allclose(scenario.tracks.velocity_x[i, last], 10.0 * np.cos(theta), atol=atol)
    sdc = scenario.sdc_track_index
    np.testing.assert_allclose(scenario.tracks.velocity_x[sdc], 10.0, atol=1e-5)
    np.testing.assert_allclose(scenario.tracks.y[sdc], 0.0, atol=1e-9)


def test_parked_cars_join_the_window_but_are_never_targets() -> None:
    parked = StaticObjects(
        x=np.array([5.0, 30.0]),
        y=np.array([-4.0, 14.0]),
        heading=np.zeros(2, np.float32),
        kind=np.full(2, KIND_INDEX["car"], np.int64),
    )
    rec = _recording(NUM_STEPS)
    rng = np.random.default_rng(0)
    cut = cut_window(rec, bare_road(), 0, rng, scenario_id="s", history_only=False, parked=parked)
    assert cut is not None
    scenario, stats = cut
    assert scenario.tracks.num_tracks == 4 and stats.tracks_by_type["VEHICLE"] == 3
    # Parked cars get the ids from STATIC_FIRST_ID, whatever the recording holds, and are never
    # targets.
    first = STATIC_FIRST_ID
    assert sorted(scenario.tracks.ids.tolist()) == [0, 1, first, first + 1]
    assert set(scenario.tracks.ids[scenario.tracks_to_predict].tolist()) == {1}
    i = scenario.track_index(first)
    xy = scenario.tracks.xy()[i][scenario.tracks.valid[i]]
    np.testing.assert_allclose(xy.mean(axis=0), [5.0, -4.0], atol=0.05)


def test_cut_window_testing_split_keeps_history_only() -> None:
    cut = _cut(_recording(NUM_STEPS), history_only=True)
    assert cut is not None
    scenario, _ = cut
    assert scenario.num_steps == 11 and scenario.tracks.valid.shape == (2, 11)
    assert len(scenario.tracks_to_predict) == 1


def test_cut_window_without_sdc_or_past_the_end_is_unusable() -> None:
    assert _cut(_recording(NUM_STEPS), start=1) is None
    assert _cut(_recording(NUM_STEPS - 1)) is None


def _convoy(cars: int) -> Recording:
    """``cars`` cars driving east at 10 m/s in rows 4 m apart (row 0 is the SDC candidate's)."""
    steps = NUM_STEPS
    t = np.arange(steps) * 0.1
    obj = np.tile(np.arange(cars), steps)
    return Recording(
        step_offsets=np.arange(0, cars * steps + 1, cars, dtype=np.int64),
        obj=obj.astype(np.int64),
        x=np.repeat(10.0 * t, cars),
        y=np.tile(4.0 * np.arange(cars), steps),
        heading=np.zeros(cars * steps, np.float32),
        speed=np.full(cars * steps, 10.0, np.float32),
        lane=np.full(cars * steps, -1, np.int64),
        edge=np.full(cars * steps, -1, np.int64),
        kind=np.full(cars, KIND_INDEX["car"], dtype=np.int64),
        signals=np.zeros((steps, 0), np.int8),
    )


def test_targets_per_window_are_drawn_around_the_mean() -> None:
    rec = _convoy(12)
    counts = []
    for seed in range(200):
        cut = cut_window(
            rec, bare_road(), 0, np.random.default_rng(seed), scenario_id="s", history_only=False
        )
        assert cut is not None
        counts.append(len(cut[0].tracks_to_predict))
    assert min(counts) >= 1 and max(counts) <= MAX_PREDICTION_AGENTS
    mean = 1 + (MAX_PREDICTION_AGENTS - 1) * TARGET_DRAW_P
    assert abs(np.mean(counts) - mean) < 0.3
    assert len(set(counts)) >= 4


def _two_places(steps: int) -> Recording:
    """Two cars driving east 500 m apart, each with a cyclist beside it."""
    t = np.arange(steps) * 0.1
    y = [0.0, 3.0, 500.0, 503.0]
    n = len(y)
    return Recording(
        step_offsets=np.arange(0, n * steps + 1, n, dtype=np.int64),
        obj=np.tile(np.arange(n), steps).astype(np.int64),
        x=np.repeat(10.0 * t, n),
        y=np.tile(y, steps),
        heading=np.zeros(n * steps, np.float32),
        speed=np.full(n * steps, 10.0, np.float32),
        lane=np.full(n * steps, -1, np.int64),
        edge=np.full(n * steps, -1, np.int64),
        kind=np.array([KIND_INDEX[k] for k in ("car", "bike", "car", "bike")], dtype=np.int64),
        signals=np.zeros((steps, 0), np.int8),
    )


def test_scenes_of_one_window_share_no_track() -> None:
    rec, rng = _two_places(NUM_STEPS), np.random.default_rng(0)

    def cut(taken: np.ndarray) -> Scenario | None:
        out = cut_window(rec, bare_road(), 0, rng, scenario_id="s", history_only=False, taken=taken)
        return None if out is None else out[0]

    first = cut(np.zeros(0, np.int64))
    assert first is not None
    second = cut(first.tracks.ids)
    assert second is not None
    assert set(first.tracks.ids.tolist()).isdisjoint(second.tracks.ids.tolist())
    assert {first.sdc_track_id, second.sdc_track_id} == {0, 2}
    # With both places taken, no car sees nothing taken.
    assert cut(np.concatenate([first.tracks.ids, second.tracks.ids])) is None


def test_listed_signals_come_first_in_link_order_and_pad_to_the_longest_step() -> None:
    listed = np.array([[False, True, True], [True, False, False], [False, False, False]])
    states = np.array([[1, 2, 3], [4, 5, 6], [7, 8, 9]], np.int8)
    stops = np.arange(9, dtype=np.float64).reshape(3, 3)
    out = _listed(np.array([10, 11, 12], np.int64), stops, states, listed)
    assert out.valid.tolist() == [[True, True], [True, False], [False, False]]
    assert out.lane_ids.tolist() == [[11, 12], [10, 0], [0, 0]]
    assert out.states.tolist() == [[2, 3], [4, 0], [0, 0]]
    assert out.stop_points_xyz[0].tolist() == [[3.0, 4.0, 5.0], [6.0, 7.0, 8.0]]
    assert out.stop_points_xyz[1].tolist() == [[0.0, 1.0, 2.0], [0.0, 0.0, 0.0]]
    assert not out.stop_points_xyz[2].any()
