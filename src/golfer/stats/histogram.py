"""Histograms of every statistic over a dataset: built one scenario at a time, merged exactly.

Legend: B bins of one statistic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from golfer.errors import DataError
from golfer.stats.measure import Samples
from golfer.stats.spec import STATS, STATS_BY_NAME, StatKind


@dataclass
class Histogram:
    """Counts of one statistic, with the exact sum and extremes of its raw values.

    Attributes:
        counts: (B,) int64 samples per bin (continuous) or per category.
        total: samples counted.
        sum, sum_sq: of the raw values (continuous only; exact, not binned).
        minimum, maximum: of the raw values (``inf``/``-inf`` while empty).
        scenarios: scenarios that gave this statistic samples (all of them, unless some gave
            none, e.g. a map that may be cut gives no map statistics).
    """

    counts: np.ndarray
    total: int = 0
    sum: float = 0.0
    sum_sq: float = 0.0
    minimum: float = float("inf")
    maximum: float = float("-inf")
    scenarios: int = 0

    def add(self, counts: np.ndarray, values: np.ndarray, continuous: bool) -> None:
        self.counts += counts
        self.total += len(values)
        if continuous and len(values):
            v = np.asarray(values, dtype=np.float64)
            self.sum += float(v.sum())
            self.sum_sq += float((v * v).sum())
            self.minimum = min(self.minimum, float(v.min()))
            self.maximum = max(self.maximum, float(v.max()))

    def merge(self, other: Histogram) -> None:
        self.counts += other.counts
        self.total += other.total
        self.scenarios += other.scenarios
        self.sum += other.sum
        self.sum_sq += other.sum_sq
        self.minimum = min(self.minimum, other.minimum)
        self.maximum = max(self.maximum, other.maximum)

    @property
    def mean(self) -> float:
        return self.sum / self.total if self.total else float("nan")

    @property
    def std(self) -> float:
        if not self.total:
            return float("nan")
        return float(np.sqrt(max(self.sum_sq / self.total - self.mean**2, 0.0)))

    def shares(self) -> np.ndarray:
        """(B,) float64 counts / total (zeros while empty)."""
        n = self.counts.sum()
        return self.counts / n if n else np.zeros(len(self.counts))


@dataclass
class DatasetStats:
    """Every statistic's histogram over the scenarios read so far."""

    scenarios: int = 0
    histograms: dict[str, Histogram] = field(
        default_factory=lambda: {s.name: Histogram(np.zeros(s.num_bins, np.int64)) for s in STATS}
    )

    def add_samples(self, samples: Samples) -> None:
        """Count one scenario's samples (a name missing from ``samples`` adds nothing)."""
        self.scenarios += 1
        for name, values in samples.items():
            spec = STATS_BY_NAME[name]
            continuous = spec.kind is StatKind.CONTINUOUS
            self.histograms[name].add(spec.bin_counts(values), values, continuous)
            self.histograms[name].scenarios += 1

    def merge(self, other: DatasetStats) -> None:
        self.scenarios += other.scenarios
        for name, hist in other.histograms.items():
            self.histograms[name].merge(hist)

    def to_json(self) -> dict[str, Any]:
        """Plain JSON: counts per bin plus the summary figures of each statistic."""
        out: dict[str, Any] = {"scenarios": self.scenarios, "stats": {}}
        for spec in STATS:
            h = self.histograms[spec.name]
            entry: dict[str, Any] = {
                "kind": spec.kind.value,
                "unit": spec.unit,
                "total": h.total,
                "scenarios": h.scenarios,
            }
            if spec.kind is StatKind.CONTINUOUS:
                entry.update(
                    mean=_finite(h.mean),
                    std=_finite(h.std),
                    min=_finite(h.minimum),
                    max=_finite(h.maximum),
                    edges=spec.edges.tolist(),
                )
            else:
                entry["categories"] = list(spec.categories)
            entry["counts"] = h.counts.tolist()
            out["stats"][spec.name] = entry
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any], where: str = "stats JSON") -> DatasetStats:
        """The inverse of :meth:`to_json` (for re-plotting saved results)."""
        out = cls(scenarios=int(data["scenarios"]))
        for spec in STATS:
            entry = data["stats"].get(spec.name)
            if entry is None:
                raise DataError(f"{where}: statistic {spec.name!r} missing")
            counts = np.asarray(entry["counts"], dtype=np.int64)
            if counts.shape != (spec.num_bins,):
                raise DataError(
                    f"{where}: {spec.name}: {len(counts)} bins, expected {spec.num_bins}"
                )
            # Files written before the per-statistic count: every scenario counted.
            h = Histogram(
                counts,
                total=int(entry["total"]),
                scenarios=int(entry.get("scenarios", out.scenarios)),
            )
            if spec.kind is StatKind.CONTINUOUS and h.total:
                h.sum = float(entry["mean"]) * h.total
                h.sum_sq = (float(entry["std"]) ** 2 + float(entry["mean"]) ** 2) * h.total
                h.minimum, h.maximum = float(entry["min"]), float(entry["max"])
            out.histograms[spec.name] = h
        return out


def _finite(value: float) -> float | None:
    return value if np.isfinite(value) else None
