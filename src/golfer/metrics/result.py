"""Typed metric outputs: per-breakdown arrays and the leaderboard summary.

Conventions of the official op, kept as they are: an entry is ``-1`` when no group of that object
type was evaluated, and ``0.0`` when groups exist but nothing was measurable (for example the
ground truth is invalid at 8 s for every vehicle).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

METRIC_NAMES = (
    "min_ade",
    "min_fde",
    "miss_rate",
    "overlap_rate",
    "mean_average_precision",
    "soft_mean_average_precision",
)
"""Per-breakdown metrics, in the official order plus soft mAP."""

_SUMMARY_KEYS = {
    "soft_map": "soft_mean_average_precision",
    "map": "mean_average_precision",
    "min_ade": "min_ade",
    "min_fde": "min_fde",
    "miss_rate": "miss_rate",
    "overlap_rate": "overlap_rate",
}
"""Leaderboard key -> per-breakdown metric, in the column order of the tables."""
LEADERBOARD_KEYS = tuple(_SUMMARY_KEYS)
"""The leaderboard's figures (:class:`LeaderboardSummary` fields), ranking metric first."""
HIGHER_IS_BETTER = frozenset({"soft_map", "map"})
"""The leaderboard figures where more is better (for the others, less is)."""
_TABLE_HEADER = ("", "Soft mAP", "mAP", "minADE", "minFDE", "MissRate", "OverlapRate")


def _mean_present(values: np.ndarray) -> float:
    """Mean of the entries that are not -1 (types absent from the data); -1 if none is present."""
    present = values[values != -1.0]
    return float(present.astype(np.float64).mean()) if present.size else -1.0


@dataclass(frozen=True)
class LeaderboardSummary:
    """The leaderboard's figures: averages over object types and measurement times.

    ``soft_map`` is the ranking metric of the challenge. Each value is the mean over the
    breakdowns (object type x time) that are not -1; breakdowns of object types absent from the
    evaluated data are left out, as community evaluation scripts do (on the official test set all
    three types are present, so this is then the plain mean over all nine). -1 if no breakdown is
    present. ``by_type`` and ``by_time`` hold the same averages per type and per time.
    """

    soft_map: float
    map: float
    min_ade: float
    min_fde: float
    miss_rate: float
    overlap_rate: float
    by_type: dict[str, dict[str, float]]
    by_time: dict[str, dict[str, float]]

    @classmethod
    def from_arrays(
        cls,
        arrays: dict[str, np.ndarray],
        type_names: tuple[str, ...],
        time_names: tuple[str, ...],
    ) -> LeaderboardSummary:
        """Summary of per-breakdown arrays laid out type-major: (types x times,)."""
        nt, ns = len(type_names), len(time_names)
        grid = {key: np.asarray(arrays[src]).reshape(nt, ns) for key, src in _SUMMARY_KEYS.items()}
        by_type = {
            t: {key: _mean_present(g[i]) for key, g in grid.items()}
            for i, t in enumerate(type_names)
        }
        by_time = {
            s: {key: _mean_present(g[:, j]) for key, g in grid.items()}
            for j, s in enumerate(time_names)
        }
        overall = {key: _mean_present(g.ravel()) for key, g in grid.items()}
        return cls(**overall, by_type=by_type, by_time=by_time)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: the six averages plus ``by_type`` and ``by_time``."""
        out: dict[str, Any] = {key: getattr(self, key) for key in _SUMMARY_KEYS}
        out["by_type"] = {k: dict(v) for k, v in self.by_type.items()}
        out["by_time"] = {k: dict(v) for k, v in self.by_time.items()}
        return out

    def format_table(self) -> str:
        """Plain-text table: one row per object type and per time, then the average."""
        rows: list[tuple[str, ...]] = []

        def row(name: str, values: dict[str, float]) -> tuple[str, ...]:
            return (name, *(_fmt(values[k]) for k in _SUMMARY_KEYS))

        for name, values in self.by_type.items():
            rows.append(row(name, values))
        for name, values in self.by_time.items():
            rows.append(row(name, values))
        rows.append(row("Average", {k: getattr(self, k) for k in _SUMMARY_KEYS}))
        return _table(_TABLE_HEADER, rows)


TABLE_LEGEND = (
    "TYPE_<object type>_<step>: the official breakdown name; <step> counts the 2 Hz future "
    "points (5 = 3 s, 9 = 5 s, 15 = 8 s ahead).\n"
    "minADE and minFDE in metres; MissRate and OverlapRate are fractions of targets; mAP and "
    "Soft mAP lie in [0, 1]; '-' marks an object type absent from the data.\n"
    "Soft mAP differs from mAP only where a target has more than one prediction within the miss "
    "threshold: soft mAP drops the later ones where mAP counts them as false positives. With one "
    "mode (the constant-velocity baseline) or well separated modes the two are equal."
)
"""What the columns and row labels of :meth:`MotionMetricsResult.format_table` mean."""


def _fmt(value: float) -> str:
    return "-" if value == -1.0 else f"{value:.4f}"


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(r: tuple[str, ...]) -> str:
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))
        )

    rule = "-" * len(line(header))
    return "\n".join([line(header), rule, *(line(r) for r in rows[:-1]), rule, line(rows[-1])])


@dataclass(frozen=True, eq=False)
class MotionMetricsResult:
    """Metrics per breakdown (object type x measurement step), like the official op's outputs.

    Attributes:
        min_ade, min_fde, miss_rate, overlap_rate, mean_average_precision,
        soft_mean_average_precision: (9,) float32 (in general: reported types x step configs).
        breakdown_names: ``TYPE_VEHICLE_5``, ..., ``TYPE_CYCLIST_15``.
        type_names: ``VEHICLE``, ``PEDESTRIAN``, ``CYCLIST``.
        time_names: a label per measurement step, e.g. ``3s`` for step 5 at 2 Hz.
    """

    min_ade: np.ndarray
    min_fde: np.ndarray
    miss_rate: np.ndarray
    overlap_rate: np.ndarray
    mean_average_precision: np.ndarray
    soft_mean_average_precision: np.ndarray
    breakdown_names: tuple[str, ...]
    type_names: tuple[str, ...]
    time_names: tuple[str, ...]

    def __post_init__(self) -> None:
        n = len(self.breakdown_names)
        if n != len(self.type_names) * len(self.time_names):
            raise ValueError("breakdown_names: expected one per (type, time)")
        for name in METRIC_NAMES:
            value = getattr(self, name)
            if not isinstance(value, np.ndarray) or value.shape != (n,):
                raise ValueError(f"{name}: expected a ({n},) array")

    def arrays(self) -> dict[str, np.ndarray]:
        """The six per-breakdown arrays by metric name."""
        return {name: getattr(self, name) for name in METRIC_NAMES}

    @property
    def summary(self) -> LeaderboardSummary:
        return LeaderboardSummary.from_arrays(self.arrays(), self.type_names, self.time_names)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``breakdown_names``, each metric as a list, and ``summary``."""
        out: dict[str, Any] = {"breakdown_names": list(self.breakdown_names)}
        out.update({k: [float(x) for x in v] for k, v in self.arrays().items()})
        out["summary"] = self.summary.to_dict()
        return out

    def format_table(self) -> str:
        """Per-breakdown rows (labelled with their horizon), then the leaderboard averages."""
        ns = len(self.time_names)
        rows = [
            (
                f"{name} ({self.time_names[i % ns]})",
                *(_fmt(float(getattr(self, m)[i])) for m in _SUMMARY_KEYS.values()),
            )
            for i, name in enumerate(self.breakdown_names)
        ]
        s = self.summary
        rows.append(("Average", *(_fmt(getattr(s, k)) for k in _SUMMARY_KEYS)))
        return _table(_TABLE_HEADER, rows)
