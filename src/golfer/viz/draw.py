"""Pictures of scenarios and predictions (matplotlib, Agg backend; GIFs with Pillow).

matplotlib and Pillow are optional (``pip install 'golfer[viz]'``) and imported only here, inside
the functions; everything else in golfer runs without them.

A picture shows, around the targets: lanes (grey centre lines, dotted inside junctions), road
lines (white/yellow, solid/broken), road edges (black; medians dashed), crosswalks and speed
bumps (filled polygons), driveways, stop signs (red octagons), traffic-signal states at the
current step (coloured dots at the stop points), agents at the current step as oriented boxes
coloured by type (targets outlined in red and starred), 1.1 s of history, the ground-truth future
(dashed) and the predicted modes of each target (colour and opacity by mode probability). Each
layer is drawn as a few LineCollections/PolyCollections, not one artist per feature, because
matplotlib's cost grows with the number of artists and a WOMD map has thousands of polylines.

Legend: A agents, T steps, K modes, N map points.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from golfer.atomic import atomic_path
from golfer.constants import (
    POLYGON_KINDS,
    STEP_S,
    MapFeatureKind,
    ObjectType,
    RoadEdgeType,
    RoadLineType,
    SignalState,
)
from golfer.csr import RaggedArray
from golfer.errors import MissingDependencyError
from golfer.predictions import Predictions
from golfer.scenario import MapFeatures, Scenario

INSTALL_HINT = "pip install 'golfer[viz]'"

TYPE_COLORS = {
    int(ObjectType.VEHICLE): "#1f77b4",
    int(ObjectType.PEDESTRIAN): "#2ca02c",
    int(ObjectType.CYCLIST): "#9467bd",
}
OTHER_COLOR = "#7f7f7f"
SDC_COLOR = "#ff7f0e"
TARGET_HUES = (18, 285, 170, 45, 330, 205, 100, 0, 240, 60)
"""Hue (degrees) of each target's modes, in ``tracks_to_predict`` order; the web viewer uses the
same, so a target has the same colour in pictures, GIFs and the viewer."""
SIGNAL_COLORS = {
    int(SignalState.UNKNOWN): "#aaaaaa",
    int(SignalState.ARROW_STOP): "#d62728",
    int(SignalState.STOP): "#d62728",
    int(SignalState.FLASHING_STOP): "#ff7f7f",
    int(SignalState.ARROW_CAUTION): "#ffbf00",
    int(SignalState.CAUTION): "#ffbf00",
    int(SignalState.FLASHING_CAUTION): "#ffe080",
    int(SignalState.ARROW_GO): "#2ca02c",
    int(SignalState.GO): "#2ca02c",
}
_YELLOW = {
    RoadLineType.BROKEN_SINGLE_YELLOW,
    RoadLineType.BROKEN_DOUBLE_YELLOW,
    RoadLineType.SOLID_SINGLE_YELLOW,
    RoadLineType.SOLID_DOUBLE_YELLOW,
    RoadLineType.PASSING_DOUBLE_YELLOW,
}
_BROKEN = {
    RoadLineType.BROKEN_SINGLE_WHITE,
    RoadLineType.BROKEN_SINGLE_YELLOW,
    RoadLineType.BROKEN_DOUBLE_YELLOW,
    RoadLineType.PASSING_DOUBLE_YELLOW,
}
_DOUBLE = {
    RoadLineType.SOLID_DOUBLE_WHITE,
    RoadLineType.BROKEN_DOUBLE_YELLOW,
    RoadLineType.SOLID_DOUBLE_YELLOW,
    RoadLineType.PASSING_DOUBLE_YELLOW,
}


def _require() -> Any:
    """``PIL.Image`` (with matplotlib on the Agg backend), or MissingDependencyError saying how to
    install them."""
    try:
        import matplotlib

        matplotlib.use("Agg", force=True)
        from PIL import Image
    except ImportError as exc:
        raise MissingDependencyError(
            f"pictures need matplotlib and Pillow ({exc.name} is missing): {INSTALL_HINT}"
        ) from None
    return Image


@dataclass(frozen=True)
class VizConfig:
    """Drawing options.

    Attributes:
        margin_m: space around the targets, their futures and their likely modes.
        min_extent_m: the smallest side of the view.
        likely_probability: modes at least this likely (and each target's likeliest) size the
            view, so that one stray unlikely mode does not zoom the scene out.
        dpi, size_in: resolution and size of the map (inches, square).
        gif_dpi: resolution of GIF frames.
        legend_in: width of the legend column right of the map (inches).
        history_steps: history drawn (up to the current step).
    """

    margin_m: float = 15.0
    min_extent_m: float = 50.0
    likely_probability: float = 0.1
    dpi: int = 110
    gif_dpi: int = 80
    size_in: float = 7.0
    legend_in: float = 2.3
    history_steps: int = 11


DEFAULT_CONFIG = VizConfig()


def mode_rgba(hue: float, probability: float) -> tuple[float, float, float, float]:
    """RGBA (0..1) of a mode in its target's hue family: likelier is darker and more opaque."""
    p = min(1.0, max(0.0, float(probability)))
    light = 0.72 - 0.40 * min(1.0, 1.6 * p)
    r, g, b = colorsys.hls_to_rgb(hue / 360.0, light, 0.85)
    return r, g, b, 0.35 + 0.65 * min(1.0, 2.0 * p)


def target_hues(scenario: Scenario, predictions: Predictions) -> list[float]:
    """Hue of each prediction row: by the target's place in ``tracks_to_predict`` (others after)."""
    order = [int(t) for t in scenario.tracks.ids[scenario.tracks_to_predict].tolist()]
    extra = [t for t in predictions.track_ids.tolist() if t not in order]
    rank = {t: i for i, t in enumerate(order + extra)}
    return [float(TARGET_HUES[rank[t] % len(TARGET_HUES)]) for t in predictions.track_ids.tolist()]


def _segments(points_xy: RaggedArray, features: np.ndarray) -> list[np.ndarray]:
    """The (V, 2) point arrays of the given features (views into ``points_xy``)."""
    return [points_xy[f] for f in features.tolist()]


def _add_lines(ax: Any, points_xy: RaggedArray, features: np.ndarray, **style: Any) -> None:
    """One LineCollection of the given features' polylines (nothing when there are none)."""
    from matplotlib.collections import LineCollection

    if len(features):
        ax.add_collection(LineCollection(_segments(points_xy, features), **style))


def _view(
    scenario: Scenario, predictions: Predictions | None, config: VizConfig
) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of a square view around the targets (or the SDC), their whole logged
    track and their likely modes."""
    tr = scenario.tracks
    idx = (
        scenario.tracks_to_predict
        if len(scenario.tracks_to_predict)
        else np.array([scenario.sdc_track_index])
    )
    xy = tr.xy()[idx]
    pts = [xy[tr.valid[idx]]]
    if predictions is not None and predictions.num_targets:
        p = predictions.scores / np.maximum(predictions.scores.sum(axis=1, keepdims=True), 1e-12)
        likely = (p >= config.likely_probability) | (p == p.max(axis=1, keepdims=True))
        pts.append(predictions.trajectories_xy[likely].reshape(-1, 2).astype(np.float64))
    allp = np.concatenate(pts) if sum(len(p) for p in pts) else np.zeros((1, 2))
    lo, hi = allp.min(0) - config.margin_m, allp.max(0) + config.margin_m
    centre = (lo + hi) / 2
    half = max(float((hi - lo).max()), config.min_extent_m) / 2
    return centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half


def _boxes(
    x: np.ndarray, y: np.ndarray, length: np.ndarray, width: np.ndarray, heading: np.ndarray
) -> np.ndarray:
    """(A, 4, 2) corners of oriented boxes."""
    c, s = np.cos(heading), np.sin(heading)
    hl, hw = length / 2, width / 2
    corners = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], np.float64)  # (4, 2) in (l, w) units
    dx = corners[None, :, 0] * hl[:, None]
    dy = corners[None, :, 1] * hw[:, None]
    return np.stack(
        [
            x[:, None] + c[:, None] * dx - s[:, None] * dy,
            y[:, None] + s[:, None] * dx + c[:, None] * dy,
        ],
        -1,
    )


def _draw_lanes(ax: Any, m: MapFeatures, xy: RaggedArray) -> list[Any]:
    from matplotlib.lines import Line2D

    lanes = np.flatnonzero(m.kinds == MapFeatureKind.LANE)
    for sel, style in (
        (lanes[~m.interpolating[lanes]], "solid"),
        (lanes[m.interpolating[lanes]], (0, (1, 2))),
    ):
        _add_lines(ax, xy, sel, colors="#c8c8c8", linewidths=0.8, linestyles=style, zorder=1)
    if len(lanes):
        return [Line2D([], [], color="#c8c8c8", lw=1, label="lane centre")]
    return []


def _draw_road_lines(ax: Any, m: MapFeatures, xy: RaggedArray) -> list[Any]:
    from matplotlib.lines import Line2D

    lines = np.flatnonzero(m.kinds == MapFeatureKind.ROAD_LINE)
    if not len(lines):
        return []
    lt = m.types[lines]
    yellow = np.isin(lt, [int(t) for t in _YELLOW])
    broken = np.isin(lt, [int(t) for t in _BROKEN])
    double = np.isin(lt, [int(t) for t in _DOUBLE])
    for is_y in (False, True):
        for is_b in (False, True):
            group = (yellow == is_y) & (broken == is_b)
            _add_lines(
                ax,
                xy,
                lines[group],
                colors="#e0b000" if is_y else "#9a9a9a",
                linewidths=np.where(double[group], 1.8, 1.0),
                linestyles=(0, (4, 3)) if is_b else "solid",
                zorder=2,
            )
    handles = [Line2D([], [], color="#9a9a9a", lw=1, label="road line (white)")]
    if yellow.any():
        handles.append(Line2D([], [], color="#e0b000", lw=1, label="road line (yellow)"))
    return handles


def _draw_road_edges(ax: Any, m: MapFeatures, xy: RaggedArray) -> list[Any]:
    from matplotlib.lines import Line2D

    edges = np.flatnonzero(m.kinds == MapFeatureKind.ROAD_EDGE)
    if not len(edges):
        return []
    median = m.types[edges] == RoadEdgeType.MEDIAN
    for sel, style in ((edges[~median], "solid"), (edges[median], (0, (6, 2)))):
        _add_lines(ax, xy, sel, colors="#303030", linewidths=1.2, linestyles=style, zorder=2)
    return [Line2D([], [], color="#303030", lw=1.2, label="road edge")]


def _draw_polygons(ax: Any, m: MapFeatures, xy: RaggedArray) -> list[Any]:
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Patch

    handles: list[Any] = []
    for kind, color, label in (
        (MapFeatureKind.CROSSWALK, "#b0b0ff", "crosswalk"),
        (MapFeatureKind.SPEED_BUMP, "#ffb0b0", "speed bump"),
        (MapFeatureKind.DRIVEWAY, "#d8e8d0", "driveway"),
    ):
        assert kind in POLYGON_KINDS
        sel = np.flatnonzero(m.kinds == kind)
        if len(sel):
            polys = [p for p in _segments(xy, sel) if len(p) >= 3]
            ax.add_collection(
                PolyCollection(polys, facecolors=color, edgecolors="none", alpha=0.5, zorder=0)
            )
            handles.append(Patch(color=color, alpha=0.5, label=label))
    return handles


def _red_markers(
    ax: Any, x: np.ndarray, y: np.ndarray, marker: str, size: float, edge: float, zorder: int
) -> None:
    """Red markers with a white edge at (x, y) (stop signs, targets)."""
    ax.scatter(
        x, y, marker=marker, s=size, c="#d62728", edgecolors="white", linewidths=edge, zorder=zorder
    )


def _draw_stop_signs(ax: Any, m: MapFeatures, xy: RaggedArray) -> list[Any]:
    from matplotlib.lines import Line2D

    stops = np.flatnonzero(m.kinds == MapFeatureKind.STOP_SIGN)
    if not len(stops):
        return []
    p = xy.values[xy.offsets[stops]]
    _red_markers(ax, p[:, 0], p[:, 1], "8", 60, 0.8, 6)
    return [Line2D([], [], marker="8", color="#d62728", lw=0, label="stop sign")]


def _draw_map(ax: Any, scenario: Scenario, step: int) -> list[Any]:
    """Draw the map's features, kind by kind; returns their legend handles."""
    m = scenario.map
    xy = m.points_xyz.with_values(m.points_xyz.values[:, :2])
    handles: list[Any] = []
    for draw in (_draw_lanes, _draw_road_lines, _draw_road_edges, _draw_polygons, _draw_stop_signs):
        handles.extend(draw(ax, m, xy))
    return handles


def _draw_signals(ax: Any, scenario: Scenario, step: int) -> list[Any]:
    from matplotlib.lines import Line2D

    handles: list[Any] = []
    sig = scenario.signals
    if sig.num_steps and sig.valid.shape[1]:
        row = min(step, sig.num_steps - 1)
        ok = sig.valid[row]
        if ok.any():
            pts = sig.stop_points_xyz[row, ok, :2]
            states = sig.states[row, ok].astype(int)
            colors = [SIGNAL_COLORS.get(s, "#aaaaaa") for s in states.tolist()]
            ax.scatter(
                pts[:, 0], pts[:, 1], s=45, c=colors, edgecolors="black", linewidths=0.5, zorder=7
            )
            for st in sorted(set(states.tolist())):
                label = f"signal {SignalState(st).name.lower().replace('_', ' ')}"
                handles.append(
                    Line2D(
                        [],
                        [],
                        marker="o",
                        color=SIGNAL_COLORS.get(st, "#aaaaaa"),
                        markeredgecolor="black",
                        lw=0,
                        label=label,
                    )
                )
    return handles


def _draw_boxes(ax: Any, scenario: Scenario, step: int) -> None:
    """The box of every agent valid at ``step``; targets outlined red, the SDC in its colour."""
    from matplotlib.collections import PolyCollection

    tr = scenario.tracks
    ok = tr.valid[:, step] if step < tr.num_steps else np.zeros(tr.num_tracks, bool)
    a = np.flatnonzero(ok)
    if not len(a):
        return
    targets = np.zeros(tr.num_tracks, bool)
    targets[scenario.tracks_to_predict] = True
    colors = np.array(
        [TYPE_COLORS.get(int(t), OTHER_COLOR) for t in tr.object_types.tolist()] or ["k"]
    )
    boxes = _boxes(
        tr.x[a, step],
        tr.y[a, step],
        tr.length[a, step].astype(np.float64),
        tr.width[a, step].astype(np.float64),
        tr.heading[a, step].astype(np.float64),
    )
    edge = np.where(targets[a], "#d62728", "black")
    lw = np.where(targets[a], 1.8, 0.5)
    sdc = a == scenario.sdc_track_index
    face = np.where(sdc, SDC_COLOR, colors[a])
    ax.add_collection(
        PolyCollection(
            list(boxes),
            facecolors=list(face),
            edgecolors=list(edge),
            linewidths=lw,
            alpha=0.85,
            zorder=8,
        )
    )


def _draw_tracks(
    ax: Any, scenario: Scenario, xy: np.ndarray, config: VizConfig, show_future: bool
) -> list[Any]:
    """The history of every agent valid at the current step and, with ``show_future``, the
    logged future of the targets; ``xy`` (A, T, 2) are the track positions."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    tr = scenario.tracks
    cur = scenario.current_time_index
    handles: list[Any] = []
    # One polyline per agent over its valid steps.
    h0 = max(0, cur - config.history_steps + 1)
    hist_tracks = np.flatnonzero(tr.valid[:, cur]) if tr.num_steps > cur else np.zeros(0, int)
    segs = [xy[i, h0 : cur + 1][tr.valid[i, h0 : cur + 1]] for i in hist_tracks.tolist()]
    segs = [s for s in segs if len(s) > 1]
    if segs:
        ax.add_collection(
            LineCollection(segs, colors="#404040", linewidths=1.2, alpha=0.8, zorder=9)
        )
        handles.append(Line2D([], [], color="#404040", lw=1.2, label="history (1.1 s)"))
    t_idx = scenario.tracks_to_predict
    if show_future and tr.num_steps > cur + 1 and len(t_idx):
        fut = [xy[i, cur:][tr.valid[i, cur:]] for i in t_idx.tolist()]
        fut = [f for f in fut if len(f) > 1]
        if fut:
            ax.add_collection(
                LineCollection(
                    fut, colors="black", linewidths=1.6, linestyles=(0, (3, 2)), zorder=11
                )
            )
            handles.append(Line2D([], [], color="black", lw=1.6, ls="--", label="ground truth"))
    return handles


def _draw_target_marks(ax: Any, scenario: Scenario, step: int) -> list[Any]:
    """A star on each target valid at ``step``."""
    from matplotlib.lines import Line2D

    tr = scenario.tracks
    t_idx = scenario.tracks_to_predict
    if not (len(t_idx) and step < tr.num_steps):
        return []
    valid_t = t_idx[tr.valid[t_idx, step]]
    _red_markers(ax, tr.x[valid_t, step], tr.y[valid_t, step], "*", 90, 0.6, 12)
    return [Line2D([], [], marker="*", color="#d62728", lw=0, markersize=10, label="target")]


def _draw_agents(
    ax: Any, scenario: Scenario, step: int, config: VizConfig, show_future: bool
) -> list[Any]:
    """Boxes, tracks and target marks; returns their legend handles and the agent types'."""
    from matplotlib.patches import Patch

    tr = scenario.tracks
    _draw_boxes(ax, scenario, step)
    xy = tr.xy()  # (A, T, 2), built once: Tracks.xy() stacks on every call
    handles = _draw_tracks(ax, scenario, xy, config, show_future)
    handles += _draw_target_marks(ax, scenario, step)
    for t in (ObjectType.VEHICLE, ObjectType.PEDESTRIAN, ObjectType.CYCLIST):
        if (tr.object_types == t).any():
            handles.append(Patch(color=TYPE_COLORS[int(t)], label=t.name.lower()))
    handles.append(Patch(color=SDC_COLOR, label="self-driving car"))
    return handles


def _draw_predictions(ax: Any, scenario: Scenario, predictions: Predictions | None) -> list[Any]:
    """Each target's modes in its own hue family (darker, thicker, more opaque = likelier)."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    if predictions is None or not predictions.num_targets:
        return []
    traj = predictions.trajectories_xy.astype(np.float64)  # (N, K, T, 2)
    p = predictions.scores.astype(np.float64)
    p = p / np.maximum(p.sum(axis=1, keepdims=True), 1e-12)
    hues = target_hues(scenario, predictions)
    rgba = np.array([[mode_rgba(h, q) for q in row] for h, row in zip(hues, p.tolist())])
    order = np.argsort(p.ravel())  # most likely drawn last (on top)
    segs = traj.reshape(-1, traj.shape[2], 2)[order]
    colors = rgba.reshape(-1, 4)[order]
    prob = p.ravel()[order]
    ax.add_collection(
        LineCollection(list(segs), colors=colors, linewidths=1.0 + 2.0 * prob, zorder=10)
    )
    ends = segs[:, -1]
    ax.scatter(ends[:, 0], ends[:, 1], s=12 + 40 * prob, c=colors, zorder=10)
    known = {int(t): t.name.lower() for t in ObjectType}
    names = {
        int(t): known.get(int(o), "other")
        for t, o in zip(predictions.track_ids.tolist(), predictions.object_types.tolist())
    }
    handles = [
        Line2D([], [], color=mode_rgba(h, 1.0), lw=2.5, label=f"modes of {t} ({names[int(t)]})")
        for h, t in zip(hues, predictions.track_ids.tolist())
    ]
    handles.append(Line2D([], [], color="none", label="darker, thicker = likelier"))
    return handles


def render_scenario(
    scenario: Scenario,
    predictions: Predictions | None = None,
    *,
    step: int | None = None,
    config: VizConfig = DEFAULT_CONFIG,
    show_future: bool = True,
    static_only: bool = False,
) -> Any:
    """A matplotlib Figure of one scenario at ``step`` (default: the current step): the map
    (square, sized to the targets and their likely modes) with the legend in a column beside it.

    ``predictions`` are those of this scenario (others are ignored). With ``static_only`` only
    what does not move is drawn (map, axes, legend, title): the background of the GIF frames.
    """
    _require()
    from matplotlib.figure import Figure

    if predictions is not None:
        predictions = predictions.select(predictions.scenario_ids == scenario.scenario_id)
    step = scenario.current_time_index if step is None else step
    width = config.size_in + config.legend_in
    fig = Figure(figsize=(width, config.size_in), dpi=config.dpi)
    # Fixed margins (not tight_layout): the map keeps its place, the legend its column.
    map_right = (config.size_in - 0.1) / width
    fig.subplots_adjust(left=0.75 / width, right=map_right, bottom=0.07, top=0.95)
    ax = fig.add_subplot(1, 1, 1)
    handles = _draw_map(ax, scenario, step)
    drawn = len(ax.collections)
    handles += _draw_signals(ax, scenario, step)
    handles += _draw_agents(ax, scenario, step, config, show_future)
    handles += _draw_predictions(ax, scenario, predictions)
    if static_only:
        for artist in ax.collections[drawn:]:
            artist.remove()
    x0, x1, y0, y1 = _view(scenario, predictions, config)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    t_s = float(scenario.timestamps_seconds[step]) if step < scenario.num_steps else step * STEP_S
    when = "" if static_only else f"  t = {t_s:.1f} s"
    ax.set_title(f"scenario {scenario.scenario_id}{when}", fontsize=10)
    unique = list({h.get_label(): h for h in reversed(handles)}.values())[::-1]
    ax.legend(
        handles=unique,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        borderaxespad=0.0,
        fontsize=7,
        frameon=False,
    )
    return fig


def _figure_rgb(fig: Any) -> np.ndarray:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def render_rgb(
    scenario: Scenario,
    predictions: Predictions | None = None,
    *,
    config: VizConfig = VizConfig(),
) -> np.ndarray:
    """The picture of ``scenario`` at its current step as an (H, W, 3) uint8 array."""
    _require()
    return _figure_rgb(render_scenario(scenario, predictions, config=config))


def save_png(
    scenario: Scenario,
    path: str | Path,
    predictions: Predictions | None = None,
    *,
    config: VizConfig = DEFAULT_CONFIG,
) -> Path:
    """Write the picture of ``scenario`` at its current step to ``path`` (PNG)."""
    image = _require()
    picture = image.fromarray(_figure_rgb(render_scenario(scenario, predictions, config=config)))
    with atomic_path(path) as tmp:
        picture.save(tmp, format="PNG", optimize=True)
    return Path(path)
