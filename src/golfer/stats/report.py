"""``golfer stats`` output: a side-by-side text table and the JSON document.

The first dataset is the reference; every other one gets its distance to it per statistic
(:mod:`golfer.stats.distance`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from golfer.stats.distance import distance
from golfer.stats.histogram import DatasetStats
from golfer.stats.spec import STATS, StatKind, StatSpec


@dataclass(frozen=True)
class Dataset:
    """One measured dataset: its label, files and statistics."""

    label: str
    paths: tuple[Path, ...]
    stats: DatasetStats


def distances(reference: Dataset, other: Dataset) -> dict[str, float]:
    """Distance from ``other`` to ``reference`` per statistic name (NaN: a side is empty)."""
    return {
        spec.name: distance(
            spec, other.stats.histograms[spec.name], reference.stats.histograms[spec.name]
        )
        for spec in STATS
    }


def to_json(datasets: Sequence[Dataset]) -> dict[str, Any]:
    """The ``--json`` document: every dataset's histograms and the distances to the first."""
    return {
        "datasets": [
            {"label": d.label, "paths": [str(p) for p in d.paths], **d.stats.to_json()}
            for d in datasets
        ],
        "distances": [
            {
                "reference": datasets[0].label,
                "dataset": d.label,
                "values": {
                    k: (v if math.isfinite(v) else None)
                    for k, v in distances(datasets[0], d).items()
                },
            }
            for d in datasets[1:]
        ],
    }


def _number(value: float) -> str:
    if not math.isfinite(value):
        return "-"
    magnitude = abs(value)
    if magnitude >= 1000:
        return f"{value:,.0f}"
    if magnitude >= 10:
        return f"{value:.1f}"
    return f"{value:.3g}"


def _summary(spec: StatSpec, stats: DatasetStats) -> str:
    h = stats.histograms[spec.name]
    if spec.kind is StatKind.CATEGORICAL:
        return f"n={h.total}"
    return f"{_number(h.mean)} ± {_number(h.std)}" if h.total else "-"


def _rows(datasets: Sequence[Dataset], dists: list[dict[str, float]]) -> list[list[str]]:
    blank = [""] * len(dists)
    rows = [["scenarios", "", *(str(d.stats.scenarios) for d in datasets), *blank]]
    for spec in STATS:
        continuous = spec.kind is StatKind.CONTINUOUS
        rows.append(
            [
                spec.name,
                spec.unit if continuous else "JS",
                *(_summary(spec, d.stats) for d in datasets),
                *(_number(dist[spec.name]) for dist in dists),
            ]
        )
        if continuous:
            continue
        shares = [d.stats.histograms[spec.name].shares() for d in datasets]
        for i, category in enumerate(spec.categories):
            if any(s[i] > 0 for s in shares):
                rows.append([f"  {category}", "", *(f"{100 * s[i]:.1f}%" for s in shares), *blank])
    return rows


def format_table(datasets: Sequence[Dataset]) -> str:
    """Text table: a row per statistic (mean ± std, or the shares of each category)."""
    dists = [distances(datasets[0], d) for d in datasets[1:]]
    header = ["statistic", "unit", *(d.label for d in datasets)]
    if len(datasets) == 2:
        header.append("distance")
    else:
        header += [f"distance {d.label}" for d in datasets[1:]]
    rows = _rows(datasets, dists)
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(cells: list[str]) -> str:
        rest = (c.rjust(w) for c, w in zip(cells[1:], widths[1:]))
        return "  ".join([cells[0].ljust(widths[0]), *rest]).rstrip()

    out = [line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)]
    if dists:
        out.append(
            f"distance to {datasets[0].label}: Wasserstein-1 in the statistic's unit (continuous), "
            "Jensen-Shannon base 2 (JS, categorical); '-' where a side has no samples"
        )
    return "\n".join(out)
