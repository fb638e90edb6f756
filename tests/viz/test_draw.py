"""Pictures: a PNG and a GIF of a hand-made scenario with every map layer and predictions."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from golfer_testing.maps import unconnected_map

from golfer.constants import MapFeatureKind, RoadLineType, SignalState
from golfer.errors import DataError
from golfer.predictions import Predictions
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals

pytest.importorskip("matplotlib")
Image = pytest.importorskip("PIL.Image")

from golfer.viz.animation import save_gif  # noqa: E402
from golfer.viz.draw import save_png  # noqa: E402
from golfer.viz.pictures import render_scenarios  # noqa: E402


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
    return unconnected_map(
        ids=[100 + i for i in range(len(parts))],
        kinds=[
            MapFeatureKind.LANE,
            MapFeatureKind.ROAD_LINE,
            MapFeatureKind.ROAD_LINE,
            MapFeatureKind.ROAD_EDGE,
            MapFeatureKind.CROSSWALK,
            MapFeatureKind.STOP_SIGN,
        ],
        types=[2, RoadLineType.SOLID_DOUBLE_YELLOW, RoadLineType.BROKEN_SINGLE_WHITE, 1, 0, 0],
        points=parts,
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


def test_view_follows_likely_modes_only() -> None:
    from golfer.viz.draw import DEFAULT_CONFIG, _view

    sc = make_scenario()
    pred = make_predictions(sc)
    base = _view(sc, pred, DEFAULT_CONFIG)
    stray = pred.trajectories_xy.copy()
    stray[0, 2] += 500.0  # the 0.1 mode of target 1 far away...
    scores = pred.scores.copy()
    scores[0] = [0.75, 0.2, 0.05]  # ...and unlikely: the view must not follow it
    unlikely = dataclasses.replace(pred, trajectories_xy=stray, scores=scores)
    assert _view(sc, unlikely, DEFAULT_CONFIG) == base
    scores[0] = [0.5, 0.2, 0.3]  # likely now: the view grows to hold it
    x0, x1, _, _ = _view(sc, dataclasses.replace(unlikely, scores=scores), DEFAULT_CONFIG)
    assert x1 - x0 > 500


def test_each_target_has_its_hue_and_the_legend_is_beside_the_map() -> None:
    from golfer.viz.draw import mode_rgba, render_scenario, target_hues

    sc = make_scenario()
    pred = make_predictions(sc)
    hues = target_hues(sc, pred)
    assert len(set(hues)) == 2
    dark, light = mode_rgba(hues[0], 0.9), mode_rgba(hues[0], 0.05)
    assert sum(dark[:3]) < sum(light[:3]) and dark[3] > light[3]  # likelier: darker, opaque
    fig = render_scenario(sc, pred)
    ax = fig.axes[0]
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    assert legend.x0 >= ax.get_window_extent().x1  # outside the map
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "modes of 1 (vehicle)" in labels and "modes of 3 (pedestrian)" in labels


def test_gif_moves_agents_truth_and_modes(tmp_path: Path) -> None:
    from golfer.viz.animation import _scene, _static_canvas
    from golfer.viz.draw import DEFAULT_CONFIG

    sc = make_scenario()
    pred = make_predictions(sc)
    gif = save_gif(sc, tmp_path / "m.gif", pred, stride=10)
    canvas = _static_canvas(sc, pred, DEFAULT_CONFIG)
    scene = _scene(sc, pred, canvas)
    left, top = canvas.box[:2]
    with Image.open(gif) as im:
        assert im.n_frames == 10
        frames = []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB")).astype(int))
    assert frames[0].shape == canvas.background.shape
    # The vehicle's box is where the log has it at each frame's step (steps 0, 10, ..., 90).
    for i, step in ((1, 10), (6, 60)):
        x, y = np.round(scene.xy[0, step]).astype(int) + np.array([left, top])
        assert tuple(frames[i][y, x]) != (255, 255, 255)
    # At step 60 the dot of the pedestrian's second mode (2 m beside its box) is at its
    # step-60 position.
    x, y = np.round(scene.modes[1, 1, 60 - 11]).astype(int) + np.array([left, top])
    r, g, b = frames[6][y, x]
    assert max(r, g, b) - min(r, g, b) > 60  # the target's hue, not grey
    assert (frames[0] != frames[-1]).any(axis=-1).mean() > 0.001
