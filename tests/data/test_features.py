"""Agent-centric sample building on hand-made scenarios: geometry, selection, masks, skips."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from golfer.constants import MapFeatureKind, SignalState
from golfer.data import FeatureConfig, build_samples, collate, road_polylines
from golfer.data.sample import SKIP_NO_TARGETS, SKIP_NONFINITE, SKIP_TARGET_INVALID
from golfer.data.tokens import (
    AGENT_COS_HEADING,
    AGENT_SIN_HEADING,
    AGENT_TIME,
    AGENT_VALID,
    AGENT_VX,
    AGENT_VY,
    AGENT_X,
    AGENT_Y,
    NO_SIGNAL,
    ROAD_DIR_X,
    ROAD_DIR_Y,
)
from golfer.errors import ConfigError
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals

from .conftest import make_map, make_tracks

CONFIG = FeatureConfig()


def test_target_lands_at_origin_heading_zero(scenario: Scenario) -> None:
    sample = build_samples(scenario, CONFIG).samples[0]
    assert sample.track_id == 100
    np.testing.assert_allclose(sample.origin_xy, [10.0, 5.0])
    assert sample.heading == pytest.approx(np.pi / 2)
    now = sample.agent_tokens[0, -1]
    np.testing.assert_allclose(now[[AGENT_X, AGENT_Y]], [0.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(now[[AGENT_SIN_HEADING, AGENT_COS_HEADING]], [0.0, 1.0], atol=1e-6)
    # It drives at 8 m/s along world +y, i.e. along its own +x.
    np.testing.assert_allclose(now[[AGENT_VX, AGENT_VY]], [8.0, 0.0], atol=1e-4)
    assert now[AGENT_TIME] == 0.0 and now[AGENT_VALID] == 1.0
    np.testing.assert_allclose(sample.agent_tokens[0, 0, AGENT_TIME], -1.0, atol=1e-6)
    np.testing.assert_allclose(
        sample.agent_tokens[0, 0, [AGENT_X, AGENT_Y]], [-8.0, 0.0], atol=1e-4
    )
    # The future: 0.8 m per step straight ahead.
    assert sample.future_mask.all()
    np.testing.assert_allclose(sample.future_xy[:, 0], 0.8 * np.arange(1, 81), atol=1e-4)
    np.testing.assert_allclose(sample.future_xy[:, 1], 0.0, atol=1e-4)


def test_point_ahead_lands_on_positive_x(scenario: Scenario) -> None:
    sample = build_samples(scenario, CONFIG).samples[0]
    # Lane 7 runs along world +y through the target: its points ahead lie on +x, direction +x.
    on_lane = (sample.road_kinds == MapFeatureKind.LANE) & (
        sample.road_signal_states == SignalState.GO
    )
    pts = sample.road_tokens[on_lane][sample.road_token_mask[on_lane]]
    np.testing.assert_allclose(pts[:, 1], 0.0, atol=1e-4)
    assert pts[:, 0].max() > 20.0
    np.testing.assert_allclose(pts[:, [ROAD_DIR_X, ROAD_DIR_Y]], [[1.0, 0.0]] * len(pts), atol=1e-5)
    # The stop sign at world (12, 12) is 7 m ahead and 2 m to the right.
    stop = sample.road_tokens[sample.road_kinds == MapFeatureKind.STOP_SIGN]
    np.testing.assert_allclose(stop[0, 0, :2], [7.0, -2.0], atol=1e-5)
    assert (sample.road_signal_states[sample.road_kinds != MapFeatureKind.LANE] == NO_SIGNAL).all()


def test_target_first_sdc_always_in_and_nearest_selection(scenario: Scenario) -> None:
    config = dataclasses.replace(CONFIG, max_agents=3)
    sample = build_samples(scenario, config).samples[0]
    assert sample.num_agents == 3
    assert sample.agent_is_sdc.tolist() == [False, True, False]
    # Nearest non-SDC agent to (10, 5) at the current step is the pedestrian at (4, -4).
    assert sample.agent_object_types.tolist() == [1, 1, 2]
    # With a small radius only the target and the SDC remain.
    near = build_samples(scenario, dataclasses.replace(CONFIG, agent_radius_m=5.0)).samples[0]
    assert near.num_agents == 2 and near.agent_is_sdc[1]


def test_nearest_polylines_and_polyline_cutting(scenario: Scenario) -> None:
    polylines = road_polylines(scenario, CONFIG)
    # 60 m lane at 0.5 m spacing: 121 points, stride 2 -> 61 points -> 4 polylines (20+20+20+1).
    lane7 = polylines.mask[: int(np.ceil(61 / 20))].sum(axis=1)
    assert lane7.tolist() == [20, 20, 20, 1]
    # The crosswalk keeps all its corners and is closed.
    cw = polylines.kinds == MapFeatureKind.CROSSWALK
    assert polylines.mask[cw].sum() == 5
    np.testing.assert_allclose(polylines.xy[cw][0, 0], polylines.xy[cw][0, 4])
    sample = build_samples(scenario, dataclasses.replace(CONFIG, max_polylines=2)).samples[0]
    assert sample.num_polylines == 2
    # The two nearest: the crosswalk (3 m to its edge) and the lane polyline through the target.
    assert set(sample.road_kinds.tolist()) == {MapFeatureKind.LANE, MapFeatureKind.CROSSWALK}
    far = build_samples(scenario, dataclasses.replace(CONFIG, road_radius_m=1.0)).samples[0]
    assert far.num_polylines == 1  # only the lane 7 polyline through the target (y -10..9)


def _moved(scenario: Scenario, angle: float, shift: tuple[float, float]) -> Scenario:
    c, s = np.cos(angle), np.sin(angle)

    def move(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return c * x - s * y + shift[0], s * x + c * y + shift[1]

    t = scenario.tracks
    x, y = move(t.x, t.y)
    vx, vy = move(t.velocity_x.astype(np.float64), t.velocity_y.astype(np.float64))
    vx, vy = vx - shift[0], vy - shift[1]
    tracks = dataclasses.replace(
        t,
        x=x,
        y=y,
        heading=(t.heading + angle).astype(np.float32),
        velocity_x=vx.astype(np.float32),
        velocity_y=vy.astype(np.float32),
    )
    pts = scenario.map.points_xyz.values.copy()
    pts[:, 0], pts[:, 1] = move(pts[:, 0], pts[:, 1])
    points = scenario.map.points_xyz.with_values(pts)
    return dataclasses.replace(
        scenario, tracks=tracks, map=dataclasses.replace(scenario.map, points_xyz=points)
    )


def test_invariant_to_rigid_motion_of_the_scene(scenario: Scenario) -> None:
    a = build_samples(scenario, CONFIG).samples
    b = build_samples(_moved(scenario, 2.1, (1234.5, -987.25)), CONFIG).samples
    assert len(a) == len(b) == 2
    for sa, sb in zip(a, b):
        for name in ("agent_tokens", "road_tokens", "future_xy"):
            np.testing.assert_allclose(
                getattr(sa, name), getattr(sb, name), atol=2e-3, err_msg=name
            )
        for name in (
            "agent_token_mask",
            "road_token_mask",
            "road_kinds",
            "agent_object_types",
            "future_mask",
        ):
            np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name), err_msg=name)
        assert sb.heading == pytest.approx(sa.heading + 2.1, abs=1e-6)


def test_invalid_history_is_masked_and_zero(scenario: Scenario) -> None:
    valid = scenario.tracks.valid.copy()
    valid[1, 3] = False
    moved = dataclasses.replace(scenario, tracks=dataclasses.replace(scenario.tracks, valid=valid))
    sample = build_samples(moved, CONFIG).samples[1]  # target: track 1
    assert not sample.agent_token_mask[0, 3] and sample.agent_token_mask[0, [2, 4]].all()
    assert (sample.agent_tokens[0, 3] == 0).all()


def _with_tracks(scenario: Scenario, **changes: np.ndarray) -> Scenario:
    return dataclasses.replace(scenario, tracks=dataclasses.replace(scenario.tracks, **changes))


def test_bad_targets_are_skipped_and_counted(scenario: Scenario) -> None:
    valid = scenario.tracks.valid.copy()
    valid[0, 10] = False
    x = scenario.tracks.x.copy()
    x[1, 10] = np.nan
    x[3, 5] = np.inf  # another agent's bad state: masked, not fatal
    result = build_samples(_with_tracks(scenario, valid=valid, x=x), CONFIG)
    assert result.samples == []
    assert result.skipped == {SKIP_TARGET_INVALID: 1, SKIP_NONFINITE: 1}
    x = scenario.tracks.x.copy()
    x[3, 5] = np.inf
    ok = build_samples(_with_tracks(scenario, x=x), CONFIG).samples[0]
    assert np.isfinite(ok.agent_tokens).all()
    ped = ok.agent_object_types.tolist().index(2)
    assert not ok.agent_token_mask[ped, 5]
    none = build_samples(
        dataclasses.replace(
            scenario,
            tracks_to_predict=np.zeros(0, np.int64),
            tracks_to_predict_difficulty=np.zeros(0, np.int8),
        ),
        CONFIG,
    )
    assert none.samples == [] and none.skipped == {SKIP_NO_TARGETS: 1}


def test_empty_roadgraph_and_testing_split(scenario_factory) -> None:  # type: ignore[no-untyped-def]
    result = build_samples(scenario_factory(num_steps=11, with_map=False), CONFIG)
    assert len(result.samples) == 2
    for s in result.samples:
        assert s.num_polylines == 0
        assert not s.future_mask.any() and (s.future_xy == 0).all()
    batch = collate(result.samples)
    assert batch.road_tokens.shape[1] == 1 and not batch.road_mask.any()
    assert not batch.target_future_mask.any()


def test_all_agents_adds_valid_agents_with_future(scenario: Scenario) -> None:
    result = build_samples(scenario, CONFIG, all_agents=True)
    assert [s.track_id for s in result.samples] == [100, 101, 102, 103]
    valid = scenario.tracks.valid.copy()
    valid[3, 11:] = False  # the pedestrian has no future: not a training target
    result = build_samples(_with_tracks(scenario, valid=valid), CONFIG, all_agents=True)
    assert [s.track_id for s in result.samples] == [100, 101, 102]


def test_map_with_non_finite_points(scenario: Scenario) -> None:
    pts = scenario.map.points_xyz.values.copy()
    pts[3] = np.nan
    points = scenario.map.points_xyz.with_values(pts)
    moved = dataclasses.replace(scenario, map=dataclasses.replace(scenario.map, points_xyz=points))
    sample = build_samples(moved, CONFIG).samples[0]
    assert np.isfinite(sample.road_tokens).all()


def test_config_checks() -> None:
    with pytest.raises(ConfigError, match="max_agents"):
        FeatureConfig(max_agents=1)
    with pytest.raises(ConfigError, match="radius"):
        FeatureConfig(road_radius_m=500.0)


def test_no_tracks_scenario_is_not_a_crash(scenario: Scenario) -> None:
    empty = Tracks(
        **{f.name: getattr(scenario.tracks, f.name)[:0] for f in dataclasses.fields(Tracks)}
    )
    s = dataclasses.replace(
        scenario,
        tracks=empty,
        tracks_to_predict=np.zeros(0, np.int64),
        tracks_to_predict_difficulty=np.zeros(0, np.int8),
        map=MapFeatures.empty(),
    )
    assert build_samples(s, CONFIG).skipped == {SKIP_NO_TARGETS: 1}


def test_short_history_is_padded_in_front(scenario: Scenario) -> None:
    early = dataclasses.replace(scenario, current_time_index=4)
    sample = build_samples(early, CONFIG).samples[0]
    assert sample.agent_token_mask[0].tolist() == [False] * 6 + [True] * 5
    np.testing.assert_allclose(sample.agent_tokens[0, -1, [AGENT_X, AGENT_Y]], 0.0, atol=1e-5)
    np.testing.assert_allclose(sample.origin_xy, [10.0, 5.0 - 8 * 0.6])
    assert sample.future_mask.all()  # steps 5..84 exist in a 91-step scenario


def _crowded_scenario(num_tracks: int, num_points: int) -> Scenario:
    """``num_tracks`` vehicles on a grid (all valid, all with a future), a map of long lanes."""
    rng = np.random.default_rng(0)
    t = np.arange(91) * 0.1
    start = rng.uniform(-150, 150, (num_tracks, 2))
    xy = start[:, None, :] + np.stack([5.0 * t, 0.0 * t], -1)[None]
    tracks = make_tracks(xy, np.zeros((num_tracks, 91)))
    lanes = [
        np.c_[np.linspace(-200, 200, 1000), np.full(1000, y)]
        for y in np.linspace(-150, 150, num_points // 1000)
    ]
    m = make_map(lanes, [MapFeatureKind.LANE] * len(lanes), list(range(len(lanes))))
    return Scenario(
        scenario_id="crowded",
        timestamps_seconds=t,
        current_time_index=10,
        sdc_track_index=0,
        tracks=tracks,
        tracks_to_predict=np.zeros(0, np.int64),
        tracks_to_predict_difficulty=np.zeros(0, np.int8),
        objects_of_interest=np.zeros(0, np.int64),
        map=m,
        signals=TrafficSignals.empty(91),
    )


def test_all_agents_memory_is_bounded_and_chunks_change_nothing() -> None:
    # Issue 17 (7): memory grew with targets x road segments (5.1 GB for 2,000 tracks and 500k
    # map points); here 600 targets and 120k points needed about 1.2 GB in one pass.
    import tracemalloc

    scenario = _crowded_scenario(600, 120_000)
    config = FeatureConfig(road_point_stride=1)
    tracemalloc.start()
    result = build_samples(scenario, config, all_agents=True)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert len(result.samples) == 600
    assert peak < 400e6, f"peak {peak / 1e6:.0f} MB"
    small = build_samples(scenario, config, all_agents=True, max_chunk_elements=50_000)
    for a, b in zip(result.samples[::37], small.samples[::37]):
        for name in ("agent_tokens", "road_tokens", "future_xy", "road_kinds"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert a.track_id == b.track_id


def test_road_ahead_ranks_polylines_by_distance_to_the_path() -> None:
    from golfer.data.features import _ahead, _Frames, _point_distances

    frames = _Frames(origin=np.array([[1.0, 2.0]]), heading=np.array([0.3]))
    # Three one-point polylines, relative to the origin: beside the path's middle, behind the
    # origin, and beyond the path's end.
    pts = np.array([[[5.0, 3.0]], [[-4.0, 0.0]], [[13.0, 4.0]]]) + frames.origin
    on = _point_distances(pts, frames, np.array([[10.0, 0.0]]))[0, :, 0]
    np.testing.assert_allclose(on, [3.0, 4.0, 5.0])  # 5 = |(13, 4) - (10, 0)|
    off = _point_distances(pts, frames, np.zeros((1, 2)))[0, :, 0]
    np.testing.assert_allclose(off, [np.sqrt(34.0), 4.0, np.sqrt(185.0)])

    tracks = make_tracks(np.zeros((1, 91, 2)), np.zeros((1, 91)))
    tracks = dataclasses.replace(
        tracks,
        velocity_x=np.full((1, 91), 30.0, np.float32),
        velocity_y=np.full((1, 91), 40.0, np.float32),
    )
    cfg = FeatureConfig(road_radius_m=60.0, road_ahead_s=2.0)
    # 2 s at 50 m/s is 100 m, capped at the 60 m radius along the velocity.
    np.testing.assert_allclose(_ahead(cfg, tracks, np.array([0]), 10), [[36.0, 48.0]])
    assert not _ahead(FeatureConfig(), tracks, np.array([0]), 10).any()
    with pytest.raises(ConfigError, match="road_ahead_s"):
        FeatureConfig(road_ahead_s=-1.0)
    with pytest.raises(ConfigError, match="twice"):
        FeatureConfig(road_radius_m=150.0, road_ahead_s=1.0)
