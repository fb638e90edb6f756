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

from collections.abc import Iterable, Sequence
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
from golfer.errors import DataError, MissingDependencyError
from golfer.predictions import Predictions
from golfer.scenario import Scenario

INSTALL_HINT = "pip install 'golfer[viz]'"

TYPE_COLORS = {
    int(ObjectType.VEHICLE): "#1f77b4",
    int(ObjectType.PEDESTRIAN): "#2ca02c",
    int(ObjectType.CYCLIST): "#9467bd",
}
OTHER_COLOR = "#7f7f7f"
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
        margin_m: space around the targets, their futures and predictions.
        min_extent_m: the smallest side of the view.
        dpi, size_in: resolution and figure size (inches).
        history_steps: history drawn (up to the current step).
    """

    margin_m: float = 20.0
    min_extent_m: float = 60.0
    dpi: int = 110
    size_in: float = 8.0
    history_steps: int = 11


def _segments(points_xy: np.ndarray, offsets: np.ndarray, features: np.ndarray) -> list[np.ndarray]:
    """The (V, 2) point arrays of the given features (views into ``points_xy``)."""
    return [points_xy[offsets[f] : offsets[f + 1]] for f in features.tolist()]


def _add_lines(
    ax: Any,
    points_xy: np.ndarray,
    offsets: np.ndarray,
    features: np.ndarray,
    **style: Any,
) -> None:
    """One LineCollection of the given features' polylines (nothing when there are none)."""
    from matplotlib.collections import LineCollection

    if len(features):
        ax.add_collection(LineCollection(_segments(points_xy, offsets, features), **style))


def _view(
    scenario: Scenario, predictions: Predictions | None, config: VizConfig
) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of a square view around targets (or the SDC), GT and predictions."""
    tr = scenario.tracks
    idx = (
        scenario.tracks_to_predict
        if len(scenario.tracks_to_predict)
        else np.array([scenario.sdc_track_index])
    )
    xy = tr.xy()[idx]
    pts = [xy[tr.valid[idx]]]
    if predictions is not None and predictions.num_targets:
        pts.append(predictions.trajectories_xy.reshape(-1, 2).astype(np.float64))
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


def _draw_map(ax: Any, scenario: Scenario, step: int) -> list[Any]:
    from matplotlib.collections import PolyCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    m = scenario.map
    xy = m.points_xyz[:, :2]
    kinds, types, off = m.kinds, m.types, m.point_offsets
    handles: list[Any] = []

    lanes = np.flatnonzero(kinds == MapFeatureKind.LANE)
    for sel, style in (
        (lanes[~m.interpolating[lanes]], "solid"),
        (lanes[m.interpolating[lanes]], (0, (1, 2))),
    ):
        _add_lines(ax, xy, off, sel, colors="#c8c8c8", linewidths=0.8, linestyles=style, zorder=1)
    if len(lanes):
        handles.append(Line2D([], [], color="#c8c8c8", lw=1, label="lane centre"))
    lines = np.flatnonzero(kinds == MapFeatureKind.ROAD_LINE)
    if len(lines):
        lt = types[lines]
        yellow = np.isin(lt, [int(t) for t in _YELLOW])
        broken = np.isin(lt, [int(t) for t in _BROKEN])
        double = np.isin(lt, [int(t) for t in _DOUBLE])
        for is_y in (False, True):
            for is_b in (False, True):
                group = (yellow == is_y) & (broken == is_b)
                _add_lines(
                    ax,
                    xy,
                    off,
                    lines[group],
                    colors="#e0b000" if is_y else "#9a9a9a",
                    linewidths=np.where(double[group], 1.8, 1.0),
                    linestyles=(0, (4, 3)) if is_b else "solid",
                    zorder=2,
                )
        handles.append(Line2D([], [], color="#9a9a9a", lw=1, label="road line (white)"))
        if yellow.any():
            handles.append(Line2D([], [], color="#e0b000", lw=1, label="road line (yellow)"))
    edges = np.flatnonzero(kinds == MapFeatureKind.ROAD_EDGE)
    if len(edges):
        median = types[edges] == RoadEdgeType.MEDIAN
        for sel, style in ((edges[~median], "solid"), (edges[median], (0, (6, 2)))):
            _add_lines(
                ax, xy, off, sel, colors="#303030", linewidths=1.2, linestyles=style, zorder=2
            )
        handles.append(Line2D([], [], color="#303030", lw=1.2, label="road edge"))
    for kind, color, label in (
        (MapFeatureKind.CROSSWALK, "#b0b0ff", "crosswalk"),
        (MapFeatureKind.SPEED_BUMP, "#ffb0b0", "speed bump"),
        (MapFeatureKind.DRIVEWAY, "#d8e8d0", "driveway"),
    ):
        assert kind in POLYGON_KINDS
        sel = np.flatnonzero(kinds == kind)
        if len(sel):
            polys = [p for p in _segments(xy, off, sel) if len(p) >= 3]
            ax.add_collection(
                PolyCollection(polys, facecolors=color, edgecolors="none", alpha=0.5, zorder=0)
            )
            handles.append(Patch(color=color, alpha=0.5, label=label))
    stops = np.flatnonzero(kinds == MapFeatureKind.STOP_SIGN)
    if len(stops):
        p = xy[off[stops]]
        ax.scatter(
            p[:, 0],
            p[:, 1],
            marker="8",
            s=60,
            c="#d62728",
            edgecolors="white",
            linewidths=0.8,
            zorder=6,
        )
        handles.append(Line2D([], [], marker="8", color="#d62728", lw=0, label="stop sign"))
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


def _draw_agents(
    ax: Any, scenario: Scenario, step: int, config: VizConfig, show_future: bool
) -> list[Any]:
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    tr = scenario.tracks
    handles: list[Any] = []
    cur = scenario.current_time_index
    ok = tr.valid[:, step] if step < tr.num_steps else np.zeros(tr.num_tracks, bool)
    a = np.flatnonzero(ok)
    targets = np.zeros(tr.num_tracks, bool)
    targets[scenario.tracks_to_predict] = True
    colors = np.array(
        [TYPE_COLORS.get(int(t), OTHER_COLOR) for t in tr.object_types.tolist()] or ["k"]
    )
    if len(a):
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
        face = np.where(sdc, "#ff7f0e", colors[a])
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
    # History of every agent valid at the current step: one polyline per agent over valid steps.
    h0 = max(0, cur - config.history_steps + 1)
    hist_tracks = np.flatnonzero(tr.valid[:, cur]) if tr.num_steps > cur else np.zeros(0, int)
    xy = tr.xy()  # (A, T, 2), built once: Tracks.xy() stacks on every call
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
    if len(t_idx) and step < tr.num_steps:
        valid_t = t_idx[tr.valid[t_idx, step]]
        ax.scatter(
            tr.x[valid_t, step],
            tr.y[valid_t, step],
            marker="*",
            s=90,
            c="#d62728",
            edgecolors="white",
            linewidths=0.6,
            zorder=12,
        )
        handles.append(
            Line2D([], [], marker="*", color="#d62728", lw=0, markersize=10, label="target")
        )
    for t in (ObjectType.VEHICLE, ObjectType.PEDESTRIAN, ObjectType.CYCLIST):
        if (tr.object_types == t).any():
            handles.append(Patch(color=TYPE_COLORS[int(t)], label=t.name.lower()))
    handles.append(Patch(color="#ff7f0e", label="self-driving car"))
    return handles


def _draw_predictions(ax: Any, predictions: Predictions | None) -> list[Any]:
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import LineCollection
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.lines import Line2D

    if predictions is None or not predictions.num_targets:
        return []
    traj = predictions.trajectories_xy.astype(np.float64)  # (N, K, T, 2)
    p = predictions.scores.astype(np.float64)
    p = p / np.maximum(p.sum(axis=1, keepdims=True), 1e-12)
    order = np.argsort(p.ravel())  # most likely drawn last (on top)
    segs = traj.reshape(-1, traj.shape[2], 2)[order]
    prob = p.ravel()[order]
    # plasma_r without its palest quarter, so that unlikely modes stay visible on white.
    cmap = ListedColormap(colormaps["plasma_r"](np.linspace(0.3, 1.0, 256)))
    rgba = cmap(prob)
    rgba[:, 3] = 0.45 + 0.55 * prob
    ax.add_collection(
        LineCollection(list(segs), colors=rgba, linewidths=1.0 + 2.0 * prob, zorder=10)
    )
    ends = segs[:, -1]
    ax.scatter(ends[:, 0], ends[:, 1], s=12 + 40 * prob, c=rgba, zorder=10)
    sm = ScalarMappable(norm=Normalize(0.0, 1.0), cmap=cmap)
    ax.figure.colorbar(sm, ax=ax, fraction=0.035, pad=0.01).set_label("mode probability")
    return [Line2D([], [], color=cmap(0.8), lw=2.5, label="predicted modes")]


def render_scenario(
    scenario: Scenario,
    predictions: Predictions | None = None,
    *,
    step: int | None = None,
    config: VizConfig = VizConfig(),
    show_future: bool = True,
) -> Any:
    """A matplotlib Figure of one scenario at ``step`` (default: the current step).

    ``predictions`` are those of this scenario (others are ignored).
    """
    _require()
    from matplotlib.figure import Figure

    if predictions is not None:
        predictions = predictions.select(predictions.scenario_ids == scenario.scenario_id)
    step = scenario.current_time_index if step is None else step
    fig = Figure(figsize=(config.size_in, config.size_in), dpi=config.dpi)
    ax = fig.add_subplot(1, 1, 1)
    handles = _draw_map(ax, scenario, step)
    handles += _draw_agents(ax, scenario, step, config, show_future)
    handles += _draw_predictions(ax, predictions)
    x0, x1, y0, y1 = _view(scenario, predictions, config)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    t_s = float(scenario.timestamps_seconds[step]) if step < scenario.num_steps else step * STEP_S
    ax.set_title(f"scenario {scenario.scenario_id}  t = {t_s:.1f} s", fontsize=10)
    unique = list({h.get_label(): h for h in reversed(handles)}.values())[::-1]
    ax.legend(handles=unique, loc="upper left", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    return fig


def _figure_rgb(fig: Any) -> np.ndarray:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def save_png(
    scenario: Scenario,
    path: str | Path,
    predictions: Predictions | None = None,
    *,
    config: VizConfig = VizConfig(),
) -> Path:
    """Write the picture of ``scenario`` at its current step to ``path`` (PNG)."""
    image = _require()
    picture = image.fromarray(_figure_rgb(render_scenario(scenario, predictions, config=config)))
    with atomic_path(path) as tmp:
        picture.save(tmp, format="PNG", optimize=True)
    return Path(path)


def save_gif(
    scenario: Scenario,
    path: str | Path,
    predictions: Predictions | None = None,
    *,
    config: VizConfig = VizConfig(),
    stride: int = 2,
    frame_ms: int = 150,
) -> Path:
    """Write an animation over the scenario's steps (every ``stride``-th) to ``path`` (GIF).

    Predictions stay drawn as made at the current step; agents move with the log.
    """
    image = _require()
    frames = []
    for step in range(0, scenario.num_steps, max(1, stride)):
        fig = render_scenario(scenario, predictions, step=step, config=config, show_future=False)
        frames.append(
            image.fromarray(_figure_rgb(fig)).convert("P", palette=image.Palette.ADAPTIVE)
        )
    if not frames:
        raise DataError(f"scenario {scenario.scenario_id}: no steps to animate")
    with atomic_path(path) as tmp:
        frames[0].save(
            tmp, format="GIF", save_all=True, append_images=frames[1:], duration=frame_ms, loop=0
        )
    return Path(path)


def _safe_name(scenario_id: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in scenario_id) or "scenario"


def render_scenarios(
    scenarios: Iterable[Scenario],
    out_dir: str | Path,
    predictions: Predictions | None = None,
    *,
    scenario_ids: Sequence[str] | None = None,
    max_scenarios: int | None = None,
    gif: bool = False,
    config: VizConfig = VizConfig(),
    progress: bool = False,
) -> list[Path]:
    """A PNG (and optionally a GIF) per scenario in ``out_dir``; returns the written paths.

    Raises:
        DataError: ``scenario_ids`` were asked for and some are not in the data.
    """
    _require()
    from tqdm import tqdm

    out = Path(out_dir)
    wanted = set(scenario_ids) if scenario_ids else None
    found: set[str] = set()
    written: list[Path] = []
    bar = tqdm(total=max_scenarios, desc="viz", unit="scenario", disable=not progress)
    for sc in scenarios:
        if wanted is not None and sc.scenario_id not in wanted:
            continue
        if max_scenarios is not None and len(found) >= max_scenarios:
            break
        found.add(sc.scenario_id)
        name = _safe_name(sc.scenario_id)
        written.append(save_png(sc, out / f"{name}.png", predictions, config=config))
        if gif:
            written.append(save_gif(sc, out / f"{name}.gif", predictions, config=config))
        bar.update(1)
        if wanted is not None and found >= wanted:
            break
    bar.close()
    if wanted is not None and wanted - found:
        raise DataError(f"scenarios not found in the data: {sorted(wanted - found)}")
    return written
