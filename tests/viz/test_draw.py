"""Pictures: a PNG and a GIF of a hand-made scenario with every map layer and predictions."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from golfer.constants import MapFeatureKind, RoadLineType, SignalState
from golfer.errors import DataError
from golfer.predictions import Predictions
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals

pytest.importorskip("matplotlib")
Image = pytest.importorskip("PIL.Image")

from golfer.viz import render_scenarios, save_gif, save_png  # noqa: E402


def make_map() -> MapFeatures:
    """A lane, a yellow and a white road line, a road edge, a crosswalk and a stop sign."""
    x = np.linspace(-50, 50, 201)
    lane = np.stack([x, np.zeros_like(x), np.zeros_like(x)], -1)
    yellow = lane + np.array([0, 2, 0])
    white = lane + np.array([0, -2, 0])
    edge = lane + np.array([0, -4, 0])
    cross = np.array([[10, -4, 0], [14, -4, 0], [14, 4, 0], [10, 4, 0]], np.float64)
    stop = np.array([[8.0, -3.0, 0.0]])
    parts = [lane, yellow, white, edge, cross, stop]
    f = len(parts)
    base = MapFeatures.empty()
    zeros = np.zeros(f + 1, np.int64)
    return dataclasses.replace(
        base,
        ids=np.arange(f, dtype=np.int64) + 100,
        kinds=np.array(
            [
                MapFeatureKind.LANE,
                MapFeatureKind.ROAD_LINE,
                MapFeatureKind.ROAD_LINE,
                MapFeatureKind.ROAD_EDGE,
                MapFeatureKind.CROSSWALK,
                MapFeatureKind.STOP_SIGN,
            ],
            np.int8,
        ),
        types=np.array(
            [2, RoadLineType.SOLID_DOUBLE_YELLOW, RoadLineType.BROKEN_SINGLE_WHITE, 1, 0, 0],
            np.int8,
        ),
        point_offsets=np.concatenate([[0], np.cumsum([len(p) for p in parts])]).astype(np.int64),
        points_xyz=np.concatenate(parts).astype(np.float64),
        speed_limit_mph=np.zeros(f, np.float32),
        interpolating=np.zeros(f, bool),
        entry_offsets=zeros,
        exit_offsets=zeros,
        stop_sign_offsets=zeros,
        left_boundary_offsets=zeros,
        right_boundary_offsets=zeros,
        left_neighbor_offsets=zeros,
        right_neighbor_offsets=zeros,
    )


def make_scenario(scenario_id: str = "viz-0") -> Scenario:
    t_steps = 91
    a = 3
    t = np.arange(t_steps) * 0.1
    x = np.stack([-20 + 8 * t, -30 + 5 * t, 12 + 0 * t])
    y = np.stack([-1 + 0 * t, 1 + 0 * t, -5 + 1.2 * t])
    f32 = np.zeros((a, t_steps), np.float32)
    tracks = Tracks(
        ids=np.array([1, 2, 3], np.int64),
        object_types=np.array([1, 3, 2], np.int8),
        x=x,
        y=y,
        z=np.zeros((a, t_steps)),
        length=f32 + np.array([[4.5], [1.8], [0.6]], np.float32),
        width=f32 + np.array([[2.0], [0.6], [0.6]], np.float32),
        height=f32 + 1.5,
        heading=f32 + np.array([[0.0], [0.0], [np.pi / 2]], np.float32),
        velocity_x=f32,
        velocity_y=f32,
        valid=np.ones((a, t_steps), bool),
    )
    signals = TrafficSignals(
        lane_ids=np.full((t_steps, 1), 100, np.int64),
        states=np.full((t_steps, 1), SignalState.GO, np.int8),
        stop_points_xyz=np.tile(np.array([8.0, 0.0, 0.0]), (t_steps, 1, 1)),
        valid=np.ones((t_steps, 1), bool),
    )
    return Scenario(
        scenario_id=scenario_id,
        timestamps_seconds=t,
        current_time_index=10,
        sdc_track_index=0,
        tracks=tracks,
        tracks_to_predict=np.array([0, 2], np.int64),
        tracks_to_predict_difficulty=np.zeros(2, np.int8),
        objects_of_interest=np.zeros(0, np.int64),
        map=make_map(),
        signals=signals,
    )


def make_predictions(scenario: Scenario) -> Predictions:
    k = np.arange(1, 81) * 0.1
    target = np.stack([-12 + 8 * k, -1 + 0 * k], -1)
    modes = np.stack([target, target + np.array([0, 3]), target * [0.5, 1]])[None]
    ped = np.stack([12 + 0 * k, -3.8 + 1.2 * k], -1)
    traj = np.concatenate(
        [modes, np.stack([ped, ped + np.array([2, 0]), ped - np.array([2, 0])])[None]]
    )
    return Predictions(
        scenario_ids=np.array([scenario.scenario_id] * 2),
        track_ids=np.array([1, 3], np.int64),
        object_types=np.array([1, 2], np.int8),
        trajectories_xy=traj.astype(np.float32),
        scores=np.array([[0.7, 0.2, 0.1], [0.5, 0.3, 0.2]], np.float32),
    )


def test_png_decodes_and_is_not_blank(tmp_path: Path) -> None:
    sc = make_scenario()
    path = save_png(sc, tmp_path / "a.png", make_predictions(sc))
    with Image.open(path) as im:
        rgb = np.asarray(im.convert("RGB"))
    assert rgb.shape[0] > 400 and rgb.shape[1] > 400
    colours = np.unique(rgb.reshape(-1, 3), axis=0)
    assert len(colours) > 50  # map, boxes, predicted modes, legend: far from a blank canvas
    white = (rgb == 255).all(axis=-1).mean()
    assert white < 0.97
    assert not list(tmp_path.glob(".*.tmp"))


def test_predictions_change_the_picture(tmp_path: Path) -> None:
    sc = make_scenario()
    with_p = np.asarray(
        Image.open(save_png(sc, tmp_path / "p.png", make_predictions(sc))).convert("RGB")
    )
    without = np.asarray(Image.open(save_png(sc, tmp_path / "n.png")).convert("RGB"))
    assert with_p.shape != without.shape or (with_p != without).any()


def test_gif_and_selection(tmp_path: Path) -> None:
    sc = make_scenario()
    gif = save_gif(sc, tmp_path / "a.gif", make_predictions(sc), stride=30)
    with Image.open(gif) as im:
        assert im.n_frames == 4
    written = render_scenarios(
        [make_scenario("x"), make_scenario("y/z")], tmp_path / "out", scenario_ids=["y/z"]
    )
    assert [p.name for p in written] == ["y_z.png"]
    with pytest.raises(DataError, match="not found"):
        render_scenarios([make_scenario("x")], tmp_path / "out", scenario_ids=["nope"])
    assert (
        len(
            render_scenarios(
                [make_scenario("a"), make_scenario("b")], tmp_path / "m", max_scenarios=1
            )
        )
        == 1
    )


def test_failed_write_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def half_written(self: object, fp: Path, *args: object, **kwargs: object) -> None:
        Path(fp).write_bytes(b"\x89PNG half")
        raise OSError("disk full")

    monkeypatch.setattr(Image.Image, "save", half_written)
    with pytest.raises(OSError, match="disk full"):
        save_png(make_scenario(), tmp_path / "a.png")
    assert not list(tmp_path.iterdir())
