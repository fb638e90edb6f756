"""Animated GIFs of a scenario: agents, ground truth and predictions move over the 9.1 s.

matplotlib draws the static part once (map, axes, legend, title) exactly as the PNG; Pillow
draws what moves onto a copy of that bitmap for each frame: signal states, agents as oriented
boxes, their 1.1 s trail, the targets' ground truth up to the frame, and each predicted mode as a
line with a dot at the frame's position on it. Redrawing the whole figure per frame (the earlier
renderer, kept as the baseline of ``bench/gif_speed.py``) costs matplotlib's full draw each time;
this costs one draw plus a few milliseconds per frame. Frames share one palette, taken from the
frame at the current step, so that quantising is a lookup rather than a search per frame.

Legend: A agents, T steps, K modes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from golfer.atomic import atomic_path
from golfer.errors import DataError
from golfer.predictions import Predictions
from golfer.scenario import Scenario
from golfer.viz.draw import (
    DEFAULT_CONFIG,
    OTHER_COLOR,
    SDC_COLOR,
    SIGNAL_COLORS,
    TYPE_COLORS,
    VizConfig,
    _boxes,
    _figure_rgb,
    _require,
    mode_rgba,
    render_scenario,
    target_hues,
)


def _rgb(hex_color: str) -> tuple[int, int, int]:
    h = hex_color.lstrip("#")
    return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)


def _over_white(rgba: tuple[float, float, float, float]) -> tuple[int, int, int]:
    """An RGBA (0..1) colour drawn over white, as 0..255 RGB."""
    r, g, b, a = rgba
    return tuple(round(255 * (a * c + 1.0 - a)) for c in (r, g, b))  # type: ignore[return-value]


@dataclass(frozen=True)
class _Canvas:
    """The static frame and the world -> pixel map of its axes.

    Attributes:
        background: (H, W, 3) uint8 static picture.
        box: (left, top, right, bottom) pixel box of the axes.
        scale: (2,) pixels per metre in x and y (y negative: image rows grow downwards).
        offset: (2,) pixel of the world origin.
        px_per_pt: pixels per typographic point (line widths).
    """

    background: np.ndarray
    box: tuple[int, int, int, int]
    scale: np.ndarray
    offset: np.ndarray
    px_per_pt: float
    image: Any  # the background as a PIL image
    axes_rgb: Any  # its axes box as a PIL image

    def px(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) world metres -> (..., 2) pixels relative to the axes box."""
        return xy * self.scale + self.offset - np.array(self.box[:2], np.float64)


def _static_canvas(
    scenario: Scenario, predictions: Predictions | None, config: VizConfig
) -> _Canvas:
    image = _require()
    fig = render_scenario(
        scenario, predictions, config=replace(config, dpi=config.gif_dpi), static_only=True
    )
    rgb = _figure_rgb(fig)  # draws the figure, so the transforms below are final
    ax = fig.axes[0]
    h = rgb.shape[0]
    (x0, y0), (x1, y1) = ax.transData.transform([[0.0, 0.0], [1.0, 1.0]])
    bb = ax.bbox
    box = (
        int(np.ceil(bb.x0)),
        int(np.ceil(h - bb.y1)),
        int(np.floor(bb.x1)),
        int(np.floor(h - bb.y0)),
    )
    return _Canvas(
        background=rgb,
        box=box,
        scale=np.array([x1 - x0, -(y1 - y0)]),
        offset=np.array([x0, h - y0]),
        px_per_pt=fig.dpi / 72.0,
        image=image.fromarray(rgb),
        axes_rgb=image.fromarray(rgb[box[1] : box[3], box[0] : box[2]]),
    )


def _dashes(
    pts: np.ndarray, steps: np.ndarray, on: float = 7.0, off: float = 5.0
) -> list[tuple[float, tuple[float, float, float, float]]]:
    """A dashed polyline as (step, (x0, y0, x1, y1)) dashes of ``on`` pixels every ``on + off``
    pixels along ``pts`` (P, 2); ``step`` is the (fractional) step where a dash starts."""
    if len(pts) < 2:
        return []
    seg = np.diff(pts, axis=0)
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])
    start = np.arange(0.0, cum[-1], on + off)
    end = np.minimum(start + on, cum[-1])
    ax, ay = np.interp(start, cum, pts[:, 0]), np.interp(start, cum, pts[:, 1])
    bx, by = np.interp(end, cum, pts[:, 0]), np.interp(end, cum, pts[:, 1])
    at = np.interp(start, cum, steps.astype(np.float64))
    return [(float(t), (a, b, c, d)) for t, a, b, c, d in zip(at, ax, ay, bx, by)]


@dataclass(frozen=True)
class _Scene:
    """Per-scenario arrays of what moves, in axes pixels."""

    xy: np.ndarray  # (A, T, 2)
    boxes: np.ndarray  # (A, T, 4, 2)
    valid: np.ndarray  # (A, T)
    fill: list[tuple[int, int, int]]
    is_target: np.ndarray  # (A,)
    modes: np.ndarray  # (N, K, 80, 2)
    mode_colors: list[list[tuple[int, int, int]]]  # over white
    mode_order: np.ndarray  # (N, K) modes by rising probability
    mode_widths: np.ndarray  # (N, K)
    signal_xy: np.ndarray  # (T, S, 2)
    truth: list[tuple[float, tuple[float, float, float, float]]]  # GT dashes from the current step


def _scene(scenario: Scenario, predictions: Predictions | None, canvas: _Canvas) -> _Scene:
    tr = scenario.tracks
    a, t = tr.valid.shape
    xy = canvas.px(tr.xy())
    corners = _boxes(
        tr.x.reshape(-1),
        tr.y.reshape(-1),
        tr.length.reshape(-1).astype(np.float64),
        tr.width.reshape(-1).astype(np.float64),
        tr.heading.reshape(-1).astype(np.float64),
    ).reshape(a, t, 4, 2)
    fill = [_rgb(TYPE_COLORS.get(int(o), OTHER_COLOR)) for o in tr.object_types.tolist()]
    if 0 <= scenario.sdc_track_index < a:
        fill[scenario.sdc_track_index] = _rgb(SDC_COLOR)
    is_target = np.zeros(a, bool)
    is_target[scenario.tracks_to_predict] = True
    modes = np.zeros((0, 0, 80, 2))
    colors: list[list[tuple[int, int, int]]] = []
    widths = np.zeros((0, 0))
    order = np.zeros((0, 0), np.int64)
    if predictions is not None and predictions.num_targets:
        p = predictions.scores.astype(np.float64)
        p = p / np.maximum(p.sum(axis=1, keepdims=True), 1e-12)
        hues = target_hues(scenario, predictions)
        modes = canvas.px(predictions.trajectories_xy.astype(np.float64))
        colors = [[_over_white(mode_rgba(h, q)) for q in row.tolist()] for h, row in zip(hues, p)]
        order = np.argsort(p, axis=1, kind="stable")
        widths = np.maximum(1, np.round((1.0 + 2.0 * p) * canvas.px_per_pt)).astype(int)
    sig = scenario.signals
    sig_xy = canvas.px(sig.stop_points_xyz[..., :2]) if sig.num_steps else np.zeros((0, 0, 2))
    cur = scenario.current_time_index
    truth = []
    for i in np.flatnonzero(is_target).tolist():
        fut = np.flatnonzero(tr.valid[i, cur:]) + cur
        truth += _dashes(xy[i, fut], fut)
    return _Scene(
        xy=xy,
        boxes=canvas.px(corners),
        valid=tr.valid,
        fill=fill,
        is_target=is_target,
        modes=modes,
        mode_colors=colors,
        mode_order=order,
        mode_widths=widths,
        signal_xy=sig_xy,
        truth=truth,
    )


def _draw_frame(
    image: Any,
    draw_module: Any,
    scenario: Scenario,
    s: _Scene,
    step: int,
    canvas: _Canvas,
    history: int,
) -> Any:
    """The frame at ``step``: the static picture with what moves drawn on its axes."""
    left, top = canvas.box[:2]
    # Opaque drawing on an RGB copy of the axes box (translucency is pre-blended over white in
    # the colours): no alpha compositing per frame, and nothing drawn spills onto the legend.
    layer = canvas.axes_rgb.copy()
    d = draw_module.Draw(layer)
    w = max(1, round(1.2 * canvas.px_per_pt))
    cur = scenario.current_time_index
    sig = scenario.signals
    if sig.num_steps and sig.valid.shape[1]:
        row = min(step, sig.num_steps - 1)
        for j in np.flatnonzero(sig.valid[row]).tolist():
            x, y = s.signal_xy[row, j]
            color = _rgb(SIGNAL_COLORS.get(int(sig.states[row, j]), "#aaaaaa"))
            d.ellipse([x - 5, y - 5, x + 5, y + 5], fill=color, outline=(0, 0, 0))
    # Ground truth of the targets from the current step (the part still ahead at this frame).
    for at, dash in s.truth:
        if at >= step - 1:
            d.line(dash, fill=(0, 0, 0), width=w)
    k = step - cur - 1  # future index of this frame
    for n in range(s.modes.shape[0]):
        for m in s.mode_order[n].tolist():  # likeliest on top
            color, width = s.mode_colors[n][m], int(s.mode_widths[n, m])
            d.line(
                [tuple(p) for p in s.modes[n, m].tolist()], fill=color, width=width, joint="curve"
            )
            if 0 <= k < s.modes.shape[2]:
                x, y = s.modes[n, m, k]
                r = 2 + width
                d.ellipse([x - r, y - r, x + r, y + r], fill=color, outline=(255, 255, 255))
    on = np.flatnonzero(s.valid[:, step]).tolist() if step < s.valid.shape[1] else []
    h0 = max(0, step - history + 1)
    for i in on:
        trail = np.flatnonzero(s.valid[i, h0 : step + 1]) + h0
        if len(trail) > 1:
            d.line([tuple(p) for p in s.xy[i, trail].tolist()], fill=(64, 64, 64), width=w)
    for i in on:
        poly = [tuple(p) for p in s.boxes[i, step].tolist()]
        edge = (214, 39, 40) if s.is_target[i] else (0, 0, 0)
        d.polygon(poly, fill=s.fill[i], outline=edge, width=2 if s.is_target[i] else 1)
    frame = canvas.image.copy()
    frame.paste(layer, (left, top))
    t_s = float(scenario.timestamps_seconds[min(step, scenario.num_steps - 1)])
    draw_module.Draw(frame).text((left + 6, top + 4), f"t = {t_s:.1f} s", fill=(0, 0, 0))
    return frame


def save_gif(
    scenario: Scenario,
    path: str | Path,
    predictions: Predictions | None = None,
    *,
    config: VizConfig = DEFAULT_CONFIG,
    stride: int = 2,
    frame_ms: int = 150,
) -> Path:
    """Write an animation over the scenario's steps (every ``stride``-th) to ``path`` (GIF).

    Agents move with the log; the targets' ground truth and each predicted mode are drawn, with
    a dot per mode at the frame's time once it is past the current step.
    """
    image = _require()
    from PIL import ImageDraw

    if predictions is not None:
        predictions = predictions.select(predictions.scenario_ids == scenario.scenario_id)
    steps = list(range(0, scenario.num_steps, max(1, stride)))
    if not steps:
        raise DataError(f"scenario {scenario.scenario_id}: no steps to animate")
    canvas = _static_canvas(scenario, predictions, config)
    scene = _scene(scenario, predictions, canvas)
    frames = [
        _draw_frame(image, ImageDraw, scenario, scene, step, canvas, config.history_steps)
        for step in steps
    ]
    ref = frames[min(range(len(steps)), key=lambda i: abs(steps[i] - scenario.current_time_index))]
    palette = ref.quantize(colors=256, method=image.Quantize.FASTOCTREE)
    quantized = [f.quantize(palette=palette, dither=image.Dither.NONE) for f in frames]
    with atomic_path(path) as tmp:
        quantized[0].save(
            tmp, format="GIF", save_all=True, append_images=quantized[1:], duration=frame_ms, loop=0
        )
    return Path(path)
