"""Overlay plots of several datasets' statistics: one PNG per group of statistics.

Continuous statistics are drawn as step histograms normalised to shares (the range cut to where
the datasets hold 99.5% of their mass), categorical ones as grouped bars. matplotlib is optional
(``pip install 'golfer[viz]'``) and imported only here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from golfer.atomic import atomic_path
from golfer.errors import MissingDependencyError
from golfer.stats.report import Dataset, distances
from golfer.stats.spec import STATS, StatKind, StatSpec

DPI = 72
"""Small files: the PNGs are meant to be committed next to the docs."""
COLUMNS = 4


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingDependencyError(
            "--plots needs matplotlib: pip install 'golfer[viz]'"
        ) from None
    return plt


def _visible_bins(shares: Sequence[np.ndarray]) -> slice:
    """Bins that hold the central 99.5% of every dataset's mass."""
    lo, hi = len(shares[0]), 0
    for s in shares:
        if s.sum() == 0:
            continue
        cdf = np.cumsum(s) / s.sum()
        lo = min(lo, int(np.searchsorted(cdf, 0.0025)))
        hi = max(hi, int(np.searchsorted(cdf, 0.9975)) + 1)
    return slice(lo, hi) if hi > lo else slice(0, len(shares[0]))


def _draw(ax: Any, spec: StatSpec, datasets: Sequence[Dataset], dist: list[float]) -> None:
    shares = [d.stats.histograms[spec.name].shares() for d in datasets]
    if spec.kind is StatKind.CONTINUOUS:
        keep = _visible_bins(shares)
        edges = spec.edges[keep.start : keep.stop + 1]
        for d, s in zip(datasets, shares):
            ax.stairs(s[keep], edges, label=d.label, linewidth=1.2)
        ax.set_xlabel(spec.unit, fontsize=7)
    else:
        used = [i for i in range(spec.num_bins) if any(s[i] > 0 for s in shares)]
        width = 0.8 / len(datasets)
        for k, (d, s) in enumerate(zip(datasets, shares)):
            ax.bar(np.arange(len(used)) + k * width, s[used], width, label=d.label)
        ax.set_xticks(np.arange(len(used)) + 0.4 - width / 2)
        ax.set_xticklabels([spec.categories[i] for i in used], rotation=45, ha="right", fontsize=6)
    title = spec.name
    if dist and math.isfinite(dist[0]):
        title += f"\n{'W1' if spec.kind is StatKind.CONTINUOUS else 'JS'} {dist[0]:.3g}"
    ax.set_title(title, fontsize=7)
    ax.tick_params(labelsize=6)


def write_plots(datasets: Sequence[Dataset], out_dir: str | Path) -> list[Path]:
    """Write ``OUT_DIR/stats_<group>.png`` for every group; returns the paths written."""
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dists = [distances(datasets[0], d) for d in datasets[1:]]
    groups: dict[str, list[StatSpec]] = {}
    for spec in STATS:
        groups.setdefault(spec.group, []).append(spec)
    written = []
    for group, specs in groups.items():
        rows = math.ceil(len(specs) / COLUMNS)
        fig, axes = plt.subplots(rows, COLUMNS, figsize=(2.6 * COLUMNS, 2.3 * rows), squeeze=False)
        # Fixed margins: tight_layout costs more than the drawing itself.
        fig.subplots_adjust(left=0.05, right=0.98, bottom=0.16, top=0.88, wspace=0.3, hspace=0.9)
        for ax, spec in zip(axes.flat, specs):
            _draw(ax, spec, datasets, [d[spec.name] for d in dists])
        for ax in list(axes.flat)[len(specs) :]:
            ax.axis("off")
        axes.flat[0].legend(fontsize=6)
        path = out / f"stats_{group}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=DPI, format="png")
        plt.close(fig)
        written.append(path)
    return written
