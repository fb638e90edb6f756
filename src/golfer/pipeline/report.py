"""The HTML evaluation report (``golfer evaluate ... --report DIR``, and the demo).

``DIR`` receives::

    index.html            the report (self-contained: tables, inline SVG charts and thumbnails)
    viewer.html           the web viewer of the worst targets' scenarios (and more, up to a limit)
    targets_NAME.csv      per-target results of each predictions file (the report's source)
    metrics.json          {NAME: golfer evaluate --json output}

The report holds: the leaderboard of every predictions file side by side, every metric by object
type and horizon, the distributions of per-target minADE and minFDE, the calibration of mode
probabilities, the worst targets (by minFDE at the longest horizon of the first file) with a
thumbnail each linking into the viewer, and the provenance of data and predictions.
"""

from __future__ import annotations

import hashlib
import html
import json
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from golfer import __version__
from golfer.atomic import atomic_write_text
from golfer.constants import MapFeatureKind, ObjectType
from golfer.errors import DataError
from golfer.metrics import METRIC_NAMES, EvaluationResult, TargetMetrics
from golfer.metrics.result import HIGHER_IS_BETTER, LEADERBOARD_KEYS
from golfer.predictions import Predictions
from golfer.scenario import Scenario
from golfer.viz.charts import PALETTE, bar_chart, calibration_chart, histogram
from golfer.viz.draw import mode_rgba, target_hues
from golfer.viz.pictures import safe_name
from golfer.viz.viewer import write_viewer

_LABELS = {
    "min_ade": "minADE (m)",
    "min_fde": "minFDE (m)",
    "miss_rate": "miss rate",
    "overlap_rate": "overlap rate",
    "mean_average_precision": "mAP",
    "soft_mean_average_precision": "soft mAP",
}
_TITLES = {
    "soft_map": "Soft mAP",
    "map": "mAP",
    "min_ade": "minADE",
    "min_fde": "minFDE",
    "miss_rate": "Miss rate",
    "overlap_rate": "Overlap rate",
}
_SUMMARY = tuple((key, _TITLES[key], key in HIGHER_IS_BETTER) for key in LEADERBOARD_KEYS)
"""(summary key, column title, higher is better), in the leaderboard's order."""
_THUMB_M = 70.0  # side of a thumbnail's view


@dataclass(frozen=True)
class ReportPaths:
    """What :func:`write_report` wrote."""

    index: Path
    viewer: Path
    metrics: Path
    targets: dict[str, Path] = field(default_factory=dict)


def _esc(text: object) -> str:
    return html.escape(str(text))


def file_digest(path: str | Path) -> str:
    """First 16 hex digits of the file's SHA-256."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:16]


def _fmt(value: float, digits: int = 4) -> str:
    return "–" if value == -1.0 or not np.isfinite(value) else f"{value:.{digits}f}"


def leaderboard_html(results: Mapping[str, EvaluationResult]) -> str:
    """Table of the leaderboard averages, one row per file; the best value of a column bold."""
    names = list(results)
    values = {key: [getattr(results[n].summary, key) for n in names] for key, _, _ in _SUMMARY}
    head = "".join(f"<th>{t}</th>" for _, t, _ in _SUMMARY)
    rows = []
    for i, name in enumerate(names):
        cells = []
        for key, _, higher in _SUMMARY:
            col = [v for v in values[key] if v != -1.0]
            best = (max(col) if higher else min(col)) if col else None
            v = values[key][i]
            text = _fmt(v)
            cells.append(
                f"<td><b>{text}</b></td>" if len(names) > 1 and v == best else f"<td>{text}</td>"
            )
        r = results[name]
        rows.append(
            f"<tr><th>{_esc(name)}</th>{''.join(cells)}<td>{r.num_targets}</td><td>{r.num_scenarios}</td></tr>"
        )
    return (
        f'<table class="board"><tr><th>predictions</th>{head}<th>targets</th><th>scenarios</th></tr>'
        + "".join(rows)
        + "</table>"
    )


def breakdown_html(results: Mapping[str, EvaluationResult]) -> str:
    """Per (type, horizon) table of every metric and file."""
    first = next(iter(results.values()))
    head = "".join(f"<th>{_esc(n)}</th>" for n in first.breakdown_names)
    rows = []
    for metric in METRIC_NAMES:
        for name, r in results.items():
            cells = "".join(f"<td>{_fmt(float(v))}</td>" for v in getattr(r, metric))
            rows.append(f"<tr><th>{_LABELS[metric]}</th><td>{_esc(name)}</td>{cells}</tr>")
    return f'<table class="breakdown"><tr><th>metric</th><th>predictions</th>{head}</tr>{"".join(rows)}</table>'


def metric_charts(results: Mapping[str, EvaluationResult]) -> str:
    first = next(iter(results.values()))
    groups = [f"{t[:3]} {s}" for t in first.metrics.type_names for s in first.metrics.time_names]
    charts = []
    for metric in METRIC_NAMES:
        values = np.array([getattr(r, metric) for r in results.values()], np.float64)
        charts.append(
            bar_chart(_LABELS[metric] + " by type and horizon", groups, list(results), values)
        )
    return "\n".join(charts)


def _last_measured(values: np.ndarray) -> np.ndarray:
    """(R,) value at the longest horizon with a measurement (NaN where none)."""
    ok = ~np.isnan(values)
    idx = np.where(ok.any(axis=1), values.shape[1] - 1 - np.argmax(ok[:, ::-1], axis=1), 0)
    out = values[np.arange(len(values)), idx]
    return np.where(ok.any(axis=1), out, np.nan)


def distribution_charts(targets: Mapping[str, TargetMetrics]) -> str:
    names = list(targets)
    t0 = next(iter(targets.values()))
    horizon = t0.time_names[-1] if t0.time_names else ""
    return "\n".join(
        [
            histogram(
                f"per-target minADE at {horizon}",
                names,
                [t.min_ade[:, -1] for t in targets.values()],
                "minADE (m)",
            ),
            histogram(
                f"per-target minFDE at {horizon}",
                names,
                [t.min_fde[:, -1] for t in targets.values()],
                "minFDE (m)",
            ),
        ]
    )


def calibration_html(targets: Mapping[str, TargetMetrics]) -> str:
    cal = [t.calibration() for t in targets.values()]
    chart = calibration_chart(
        "calibration of mode probabilities",
        list(targets),
        [c[0] for c in cal],
        [c[1] for c in cal],
        [c[2] for c in cal],
    )
    rows = []
    for name, (p, o, n) in zip(targets, cal):
        ok = n > 0
        ece = float(np.sum(n[ok] * np.abs(p[ok] - o[ok])) / max(n[ok].sum(), 1))
        rows.append(f"<tr><th>{_esc(name)}</th><td>{ece:.3f}</td><td>{int(n.sum())}</td></tr>")
    table = (
        '<table class="board"><tr><th>predictions</th><th>expected calibration error</th>'
        f"<th>modes</th></tr>{''.join(rows)}</table>"
    )
    return chart + table


def worst_targets(targets: TargetMetrics, n: int) -> np.ndarray:
    """Rows of the ``n`` targets with the largest minFDE at their longest measured horizon."""
    fde = _last_measured(targets.min_fde)
    order = np.argsort(-np.where(np.isnan(fde), -np.inf, fde), kind="stable")
    return order[: min(n, int(np.isfinite(fde).sum()))]


def thumbnail_svg(scenario: Scenario, track_id: int, predictions: Predictions | None) -> str:
    """A small top view around one target: lanes, road edges, its history, ground truth and
    predicted modes (darker and thicker = likelier)."""
    tr = scenario.tracks
    (a,) = np.flatnonzero(tr.ids == track_id)[:1] if (tr.ids == track_id).any() else (None,)
    if a is None:
        raise DataError(f"scenario {scenario.scenario_id}: no track {track_id}")
    cur = scenario.current_time_index
    valid = tr.valid[a]
    ref = cur if valid[cur] else int(np.flatnonzero(valid)[0])
    cx, cy = float(tr.x[a, ref]), float(tr.y[a, ref])
    own = None
    if predictions is not None:
        hit = (predictions.scenario_ids == scenario.scenario_id) & (
            predictions.track_ids == track_id
        )
        own = predictions.select(hit) if hit.any() else None
    if own is not None:  # centre on the ground truth and the likeliest mode
        ends = np.concatenate([tr.xy()[a][valid], own.trajectories_xy[0, 0]])
        cx, cy = (ends.min(0) + ends.max(0)) / 2
    size, half = 200, _THUMB_M / 2

    def pts(xy: np.ndarray) -> str:
        sx = (xy[:, 0] - cx + half) / _THUMB_M * size
        sy = (cy - xy[:, 1] + half) / _THUMB_M * size
        return " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(sx, sy))

    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" class="thumb" width="{size}" height="{size}" viewBox="0 0 {size} {size}">'
    ]
    out.append(f'<rect width="{size}" height="{size}" fill="#fff" stroke="#ccc"/>')
    out += _thumbnail_map(scenario, cx, cy, half, pts)
    hist = np.flatnonzero(valid[: cur + 1])
    if len(hist) > 1:
        out.append(
            f'<polyline points="{pts(tr.xy()[a, hist])}" fill="none" stroke="#444" stroke-width="2"/>'
        )
    fut = np.flatnonzero(valid[cur:]) + cur
    if len(fut) > 1:
        out.append(
            f'<polyline points="{pts(tr.xy()[a, fut])}" fill="none" stroke="#000" stroke-width="1.6" stroke-dasharray="4 3"/>'
        )
    if own is not None:
        p = own.scores[0].astype(np.float64)
        p = p / p.sum() if p.sum() > 0 else np.full_like(p, 1 / len(p))
        (hue,) = target_hues(scenario, own)
        for k in np.argsort(p).tolist():  # likeliest on top
            r, g, b, alpha = mode_rgba(hue, p[k])
            color = f"rgb({255 * r:.0f},{255 * g:.0f},{255 * b:.0f})"
            out.append(
                f'<polyline points="{pts(own.trajectories_xy[0, k].astype(np.float64))}" '
                f'fill="none" stroke="{color}" stroke-opacity="{alpha:.2f}" '
                f'stroke-width="{1 + 2.5 * p[k]:.2f}"/>'
            )
    out.append(f'<text x="4" y="{size - 4}" font-size="9" fill="#666">{_THUMB_M:.0f} m</text>')
    out.append("</svg>")
    return "\n".join(out)


def _thumbnail_map(
    scenario: Scenario, cx: float, cy: float, half: float, pts: Callable[[np.ndarray], str]
) -> list[str]:
    """Lanes, road lines and edges, clipped to the view (runs of points inside it)."""
    m = scenario.map
    xy = m.points_xyz.values[:, :2]
    inside = (np.abs(xy[:, 0] - cx) < half * 1.1) & (np.abs(xy[:, 1] - cy) < half * 1.1)
    feature = m.points_xyz.row_index()
    out = []
    for kind, color, width in (
        (MapFeatureKind.LANE, "#cccccc", 0.8),
        (MapFeatureKind.ROAD_LINE, "#aaaaaa", 0.8),
        (MapFeatureKind.ROAD_EDGE, "#333333", 1.0),
    ):
        keep = inside & (m.kinds[feature] == kind)
        idx = np.flatnonzero(keep)
        if not idx.size:
            continue
        # A run breaks where the next kept point is not the next point of the same feature.
        breaks = np.flatnonzero((np.diff(idx) != 1) | (np.diff(feature[idx]) != 0)) + 1
        for run in np.split(idx, breaks):
            if len(run) > 1:
                out.append(
                    f'<polyline points="{pts(xy[run])}" fill="none" stroke="{color}" '
                    f'stroke-width="{width}"/>'
                )
    return out


def worst_html(
    targets: Mapping[str, TargetMetrics],
    rows: np.ndarray,
    thumbs: Mapping[tuple[str, int], str],
    viewer_name: str,
) -> str:
    first = next(iter(targets.values()))
    names = list(targets)
    head = "".join(f"<th>minADE / minFDE ({_esc(n)})</th>" for n in names)
    lines = []
    for rank, r in enumerate(rows.tolist(), 1):
        sid, tid = str(first.scenario_ids[r]), int(first.track_ids[r])
        link = f"{viewer_name}#scenario={sid}&amp;track={tid}"
        cells = []
        for t in targets.values():
            hit = np.flatnonzero((t.scenario_ids == sid) & (t.track_ids == tid))
            if hit.size:
                j = int(hit[0])
                cells.append(
                    f"<td>{_fmt(_last_measured(t.min_ade[j : j + 1])[0], 2)} / "
                    f"{_fmt(_last_measured(t.min_fde[j : j + 1])[0], 2)}</td>"
                )
            else:
                cells.append("<td>–</td>")
        otype = ObjectType(int(first.object_types[r])).name.lower()
        thumb = thumbs.get((sid, tid), "")
        lines.append(
            f'<tr><td>{rank}</td><td><a href="{link}">{thumb}</a></td>'
            f'<td><a href="{link}">{_esc(sid)}</a></td><td>{tid}</td><td>{otype}</td>{"".join(cells)}</tr>'
        )
    return (
        f'<table class="worst"><tr><th>#</th><th>view</th><th>scenario</th><th>track</th>'
        f"<th>type</th>{head}</tr>{''.join(lines)}</table>"
    )


def provenance_html(provenance: Mapping[str, str]) -> str:
    rows = "".join(f"<tr><th>{_esc(k)}</th><td>{_esc(v)}</td></tr>" for k, v in provenance.items())
    return f'<table class="prov">{rows}</table>'


_STYLE = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 20px auto; max-width: 1180px; color: #222; }
h1 { font-size: 22px; } h2 { font-size: 17px; margin-top: 28px; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 8px 0; font-size: 12px; }
td, th { border: 1px solid #ddd; padding: 3px 7px; text-align: right; }
th { background: #f5f5f5; } .prov td, .prov th, .worst td { text-align: left; }
.charts { display: flex; flex-wrap: wrap; gap: 10px; } .chart { border: 1px solid #eee; }
.note { color: #555; font-size: 12px; max-width: 900px; }
"""


def report_html(
    results: Mapping[str, EvaluationResult],
    worst: str,
    provenance: Mapping[str, str],
    viewer_name: str,
    title: str,
) -> str:
    targets = {n: r.targets for n, r in results.items() if r.targets is not None}
    sections = [
        f"<h1>{_esc(title)}</h1>",
        f'<p class="note">Interactive scenes: <a href="{viewer_name}">{viewer_name}</a>. '
        "Per-target tables: "
        + ", ".join(
            f'<a href="targets_{safe_name(n)}.csv">targets_{safe_name(n)}.csv</a>' for n in targets
        )
        + '; all metrics: <a href="metrics.json">metrics.json</a>.</p>',
        "<h2>Leaderboard</h2>",
        leaderboard_html(results),
        '<p class="note">Averages over object types and horizons present in the data (the '
        "challenge's ranking metric is soft mAP). Bold: best of the column.</p>",
        "<h2>Metrics by object type and horizon</h2>",
        f'<div class="charts">{metric_charts(results)}</div>',
        breakdown_html(results),
        "<h2>Per-target errors</h2>",
        f'<div class="charts">{distribution_charts(targets)}</div>',
        "<h2>Calibration of mode probabilities</h2>",
        f'<div class="charts">{calibration_html(targets)}</div>',
        '<p class="note">Each counted mode of each target measured at the longest horizon is one '
        "sample: its probability (x, in 10 bins) against how often such a mode is the one closest "
        "to the ground truth (y). On the diagonal, probabilities mean what they say.</p>",
        "<h2>Worst targets</h2>",
        f'<p class="note">By minFDE at the longest measured horizon of '
        f"{_esc(next(iter(results)))}; click a row to open it in the viewer.</p>",
        worst,
        "<h2>Provenance</h2>",
        provenance_html(provenance),
    ]
    return (
        f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{_esc(title)}</title>'
        f"<style>{_STYLE}</style></head><body>{''.join(sections)}</body></html>"
    )


def default_provenance(
    data: Sequence[str | Path], predictions: Mapping[str, str | Path]
) -> dict[str, str]:
    """Who made the report from what: golfer version, time, data and predictions files (SHA-256)."""
    out = {"golfer": __version__, "written": time.strftime("%Y-%m-%d %H:%M:%S %Z")}
    for i, path in enumerate(data):
        p = Path(path)
        out[f"data {i + 1}"] = f"{p} ({p.stat().st_size:,} bytes, sha256 {file_digest(p)})"
    for name, path in predictions.items():
        p = Path(path)
        out[f"predictions {name}"] = f"{p} ({p.stat().st_size:,} bytes, sha256 {file_digest(p)})"
    return out


def _thumbnails(
    scenarios: Iterable[Scenario], wanted: set[tuple[str, int]], predictions: Predictions | None
) -> tuple[dict[tuple[str, int], str], list[str]]:
    """SVG thumbnails of the ``wanted`` (scenario, track) targets, and the other scenario ids."""
    wanted_ids = {s for s, _ in wanted}
    thumbs: dict[tuple[str, int], str] = {}
    others: list[str] = []
    for sc in scenarios:
        if sc.scenario_id not in wanted_ids:
            others.append(sc.scenario_id)
            continue
        for sid, tid in wanted:
            if sid == sc.scenario_id:
                thumbs[(sid, tid)] = thumbnail_svg(sc, tid, predictions)
    return thumbs, others


def write_report(
    out_dir: str | Path,
    results: Mapping[str, EvaluationResult],
    predictions: Mapping[str, Predictions],
    scenarios: Callable[[], Iterable[Scenario]],
    *,
    provenance: Mapping[str, str] | None = None,
    num_worst: int = 12,
    max_viewer_scenarios: int = 50,
    title: str = "golfer evaluation report",
) -> ReportPaths:
    """Write the report of evaluated predictions (``evaluate_predictions(..., per_target=True)``).

    Args:
        results: evaluation of each predictions file, by name (the first ranks the worst list).
        predictions: the same files' predictions (for thumbnails and the viewer).
        scenarios: a callable giving the evaluated scenarios afresh (they are read twice: for the
            thumbnails and for the viewer).
        provenance: rows of the provenance table (see :func:`default_provenance`).

    Raises:
        DataError: a result has no per-target rows.
    """
    out = Path(out_dir)
    if not results:
        raise DataError("report: no predictions to report on")
    missing = [n for n, r in results.items() if r.targets is None]
    if missing:
        raise DataError(f"report: evaluate {missing} with per_target=True")
    targets = {n: r.targets for n, r in results.items() if r.targets is not None}
    first_name = next(iter(results))
    worst_rows = worst_targets(targets[first_name], num_worst)
    first = targets[first_name]
    wanted = {(str(first.scenario_ids[r]), int(first.track_ids[r])) for r in worst_rows.tolist()}
    wanted_ids = {s for s, _ in wanted}
    thumbs, others = _thumbnails(scenarios(), wanted, predictions.get(first_name))
    # The worst targets' scenarios first, then the others in data order, up to the limit.
    viewer_ids = sorted(wanted_ids) + others[: max(0, max_viewer_scenarios - len(wanted_ids))]
    paths = ReportPaths(
        index=out / "index.html", viewer=out / "viewer.html", metrics=out / "metrics.json"
    )
    out.mkdir(parents=True, exist_ok=True)
    for name, t in targets.items():
        paths.targets[name] = t.write_csv(out / f"targets_{safe_name(name)}.csv")
    atomic_write_text(
        paths.metrics, json.dumps({n: r.to_dict() for n, r in results.items()}, indent=2) + "\n"
    )
    write_viewer(
        paths.viewer,
        scenarios(),
        dict(predictions),
        scenario_ids=viewer_ids,
        title=f"{title}: scenes",
        targets=targets,
    )
    worst = worst_html(targets, worst_rows, thumbs, paths.viewer.name)
    atomic_write_text(
        paths.index, report_html(results, worst, provenance or {}, paths.viewer.name, title)
    )
    return paths


__all__ = [
    "PALETTE",
    "ReportPaths",
    "default_provenance",
    "file_digest",
    "thumbnail_svg",
    "worst_targets",
    "write_report",
]
