"""Small inline SVG charts for the HTML report: grouped bars, step histograms, line plots.

Pure string building (no plotting library), so that the report needs nothing beyond golfer
itself and renders in any browser. Every chart has a title, labelled axes and a legend.
"""

from __future__ import annotations

import html
from collections.abc import Sequence

import numpy as np

PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
"""Colour of each series (predictions file), in order."""

_W, _H = 460, 240
_L, _R, _T, _B = 48, 10, 26, 46  # margins: left, right, top, bottom


def _esc(text: object) -> str:
    return html.escape(str(text))


def _ticks(lo: float, hi: float, n: int = 5) -> np.ndarray:
    if not np.isfinite(lo) or not np.isfinite(hi) or hi <= lo:
        hi = lo + 1.0
    raw = (hi - lo) / n
    mag = 10 ** np.floor(np.log10(raw))
    step = min((m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw), default=raw)
    return np.arange(np.floor(lo / step) * step, hi + step * 0.5, step)


def _frame(title: str, x_label: str, y_label: str, y_ticks: np.ndarray, y_of: object) -> list[str]:
    """Title, y grid with tick labels and axis labels (``y_of`` maps a value to a pixel row)."""
    out = [
        f'<svg class="chart" xmlns="http://www.w3.org/2000/svg" width="{_W}" height="{_H}" '
        f'viewBox="0 0 {_W} {_H}" role="img" aria-label="{_esc(title)}">',
        f'<text x="{_W / 2}" y="16" text-anchor="middle" font-size="13" font-weight="bold">'
        f"{_esc(title)}</text>",
    ]
    for t in y_ticks:
        y = y_of(t)  # type: ignore[operator]
        out.append(f'<line x1="{_L}" x2="{_W - _R}" y1="{y:.1f}" y2="{y:.1f}" stroke="#e4e4e4"/>')
        out.append(
            f'<text x="{_L - 4}" y="{y + 4:.1f}" text-anchor="end" font-size="10">{t:g}</text>'
        )
    out.append(
        f'<text x="12" y="{(_T + _H - _B) / 2}" font-size="11" text-anchor="middle" '
        f'transform="rotate(-90 12 {(_T + _H - _B) / 2})">{_esc(y_label)}</text>'
    )
    out.append(
        f'<text x="{(_L + _W - _R) / 2}" y="{_H - 4}" font-size="11" text-anchor="middle">'
        f"{_esc(x_label)}</text>"
    )
    return out


def _legend(names: Sequence[str], x: float = _L + 6, y: float = _T + 4) -> list[str]:
    out = []
    for i, name in enumerate(names):
        c = PALETTE[i % len(PALETTE)]
        yy = y + 13 * i
        out.append(f'<rect x="{x}" y="{yy}" width="10" height="8" fill="{c}"/>')
        out.append(f'<text x="{x + 14}" y="{yy + 8}" font-size="10">{_esc(name)}</text>')
    return out


def _close(out: list[str], series: Sequence[str], legend_x: float) -> str:
    """The chart's SVG text: its elements, the legend at ``legend_x``, the closing tag."""
    return "\n".join([*out, *_legend(series, x=legend_x), "</svg>"])


def bar_chart(
    title: str,
    groups: Sequence[str],
    series: Sequence[str],
    values: np.ndarray,
    y_label: str = "",
) -> str:
    """Grouped bars: ``values`` (len(series), len(groups)); NaN or -1 bars are left out."""
    v = np.asarray(values, np.float64)
    shown = np.where((v == -1) | ~np.isfinite(v), np.nan, v)
    top = np.nanmax(shown) if np.isfinite(shown).any() else 1.0
    ticks = _ticks(0.0, float(top) if top > 0 else 1.0)
    y_max = float(ticks[-1])

    def y_of(val: float) -> float:
        return _H - _B - (val / y_max) * (_H - _B - _T)

    out = _frame(title, "", y_label, ticks, y_of)
    gw = (_W - _L - _R) / max(len(groups), 1)
    bw = gw * 0.8 / max(len(series), 1)
    for g, name in enumerate(groups):
        x0 = _L + g * gw + gw * 0.1
        for s in range(len(series)):
            val = shown[s, g]
            if np.isnan(val):
                continue
            y = y_of(val)
            out.append(
                f'<rect x="{x0 + s * bw:.1f}" y="{y:.1f}" width="{bw * 0.92:.1f}" '
                f'height="{_H - _B - y:.1f}" fill="{PALETTE[s % len(PALETTE)]}">'
                f"<title>{_esc(series[s])} {_esc(name)}: {val:.4g}</title></rect>"
            )
        out.append(
            f'<text x="{x0 + gw * 0.4:.1f}" y="{_H - _B + 12}" font-size="9" '
            f'text-anchor="middle">{_esc(name)}</text>'
        )
    return _close(out, series, _W - _R - 110)


def histogram(
    title: str, series: Sequence[str], samples: Sequence[np.ndarray], x_label: str, bins: int = 20
) -> str:
    """Step histograms (share of targets per bin) of each series' finite samples."""
    finite = [np.asarray(s, np.float64)[np.isfinite(s)] for s in samples]
    allv = np.concatenate([f for f in finite if f.size] or [np.zeros(1)])
    hi = float(np.quantile(allv, 0.98)) if allv.size > 1 else float(allv.max(initial=1.0))
    hi = hi if hi > 0 else 1.0
    edges = np.linspace(0.0, hi, bins + 1)
    shares = [
        np.histogram(np.clip(f, 0, hi), edges)[0] / max(f.size, 1) for f in finite
    ]  # (bins,) each
    ticks = _ticks(0.0, max((float(s.max()) for s in shares if s.size), default=1.0) or 1.0)
    y_max = float(ticks[-1])

    def y_of(val: float) -> float:
        return _H - _B - (val / y_max) * (_H - _B - _T)

    def x_of(val: float) -> float:
        return _L + (val / hi) * (_W - _L - _R)

    out = _frame(title, x_label, "share of targets", ticks, y_of)
    for t in _ticks(0.0, hi):
        if t <= hi:
            out.append(
                f'<text x="{x_of(t):.1f}" y="{_H - _B + 12}" font-size="9" text-anchor="middle">{t:g}</text>'
            )
    for s, share in enumerate(shares):
        pts = [(x_of(edges[0]), y_of(0.0))]
        for i, h in enumerate(share):
            pts += [(x_of(edges[i]), y_of(h)), (x_of(edges[i + 1]), y_of(h))]
        pts.append((x_of(edges[-1]), y_of(0.0)))
        path = " ".join(f"{x:.1f},{y:.1f}" for x, y in pts)
        out.append(
            f'<polyline points="{path}" fill="none" stroke="{PALETTE[s % len(PALETTE)]}" '
            f'stroke-width="1.8"><title>{_esc(series[s])}: {finite[s].size} targets</title></polyline>'
        )
    return _close(out, series, _W - _R - 110)


def calibration_chart(
    title: str,
    series: Sequence[str],
    predicted: Sequence[np.ndarray],
    observed: Sequence[np.ndarray],
    counts: Sequence[np.ndarray],
) -> str:
    """Reliability diagram: mean predicted probability (x) against observed frequency (y) per
    bin, one line per series, bins without samples left out; the diagonal is perfect calibration."""

    def y_of(val: float) -> float:
        return _H - _B - val * (_H - _B - _T)

    def x_of(val: float) -> float:
        return _L + val * (_W - _L - _R)

    out = _frame(title, "predicted mode probability", "observed frequency", _ticks(0, 1), y_of)
    for t in _ticks(0.0, 1.0):
        out.append(
            f'<text x="{x_of(t):.1f}" y="{_H - _B + 12}" font-size="9" text-anchor="middle">{t:g}</text>'
        )
    out.append(
        f'<line x1="{x_of(0)}" y1="{y_of(0)}" x2="{x_of(1)}" y2="{y_of(1)}" stroke="#999" '
        'stroke-dasharray="4 3"/>'
    )
    for s in range(len(series)):
        ok = counts[s] > 0
        c = PALETTE[s % len(PALETTE)]
        pts = [(x_of(p), y_of(o)) for p, o in zip(predicted[s][ok], observed[s][ok])]
        if pts:
            path = " ".join(f"{x:.1f},{y:.1f}" for x, y in pts)
            out.append(f'<polyline points="{path}" fill="none" stroke="{c}" stroke-width="1.8"/>')
        for (x, y), n in zip(pts, counts[s][ok]):
            out.append(
                f'<circle cx="{x:.1f}" cy="{y:.1f}" r="3" fill="{c}"><title>{_esc(series[s])}: '
                f"{int(n)} modes</title></circle>"
            )
    return _close(out, series, _L + 6)
