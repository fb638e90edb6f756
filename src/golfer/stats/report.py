"""``golfer stats`` output: a side-by-side text table and the JSON document.

The first dataset is the reference; every other one gets its distance to it per statistic
(:mod:`golfer.stats.distance`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from golfer.stats.distance import distance
from golfer.stats.histogram import DatasetStats
from golfer.stats.spec import STATS, StatKind, StatSpec


@dataclass(frozen=True)
class Dataset:
    """One measured dataset: its label, files and statistics.

    Attributes:
        chance: for a dataset compared with a reference, the median and 90th percentile of the
            distances from samples of the reference's size drawn from this dataset to all of it
            (:mod:`golfer.stats.floor`), per statistic name (None: no draw had samples); empty
            when not measured.
        chance_draws: samples those quantiles come from (0: not measured).
    """

    label: str
    paths: tuple[Path, ...]
    stats: DatasetStats
    chance: dict[str, list[float | None]] = field(default_factory=dict)
    chance_draws: int = 0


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
                **_chance_json(datasets[0], d),
            }
            for d in datasets[1:]
        ],
    }


def _chance_json(reference: Dataset, d: Dataset) -> dict[str, Any]:
    if not d.chance_draws:
        return {}
    size = reference.stats.scenarios
    return {
        "chance": {
            "sample_size": size,
            "sample_sizes": {
                name: h.scenarios
                for name, h in reference.stats.histograms.items()
                if h.scenarios != size
            },
            "draws": d.chance_draws,
            "p50": {k: v[0] for k, v in d.chance.items()},
            "p90": {k: v[1] for k, v in d.chance.items()},
        }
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


def _chance_cell(d: Dataset, name: str) -> str:
    value = d.chance.get(name, [None, None])[1]
    return "-" if value is None else _number(value)


def _rows(datasets: Sequence[Dataset], dists: list[dict[str, float]]) -> list[list[str]]:
    chanced = [d for d in datasets[1:] if d.chance_draws]
    blank = [""] * (len(dists) + len(chanced))
    rows = [["scenarios", "", *(str(d.stats.scenarios) for d in datasets), *blank]]
    for spec in STATS:
        continuous = spec.kind is StatKind.CONTINUOUS
        rows.append(
            [
                spec.name,
                spec.unit if continuous else "JS",
                *(_summary(spec, d.stats) for d in datasets),
                *(_number(dist[spec.name]) for dist in dists),
                *(_chance_cell(d, spec.name) for d in chanced),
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
    chanced = [d for d in datasets[1:] if d.chance_draws]
    if len(datasets) == 2:
        header += ["distance", *(["chance p90"] if chanced else [])]
    else:
        header += [f"distance {d.label}" for d in datasets[1:]]
        header += [f"chance p90 {d.label}" for d in chanced]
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
    if chanced:
        out.append(
            f"chance p90: 90th percentile of the distances from {chanced[0].chance_draws} random "
            f"samples of {datasets[0].stats.scenarios} scenario(s) (the size of "
            f"{datasets[0].label}) to the whole dataset: a distance under it, "
            f"{datasets[0].label} is too small to tell from none"
        )
    return "\n".join(out)
