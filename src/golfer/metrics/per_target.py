"""Per-target results: each evaluated target's minADE, minFDE, miss and overlap per horizon.

Legend: R targets (prediction groups), S measurement horizons (3/5/8 s), K counted modes.

:func:`target_metrics` turns the per-group measurements of one batch into rows; the rows of many
batches are joined with :meth:`TargetMetrics.concatenate`. :meth:`TargetMetrics.aggregate` gives
back the per-(type, horizon) means of ``golfer evaluate`` (same conventions: -1 for a type
without targets, 0.0 where targets exist but none was measurable), so the table and the
leaderboard cannot disagree. mAP and soft mAP rank every mode of every target of a bucket
together; they have no per-target value and stay aggregate-only.

The CSV file has one row per target: ``scenario_id, track_id, object_type, trajectory_type``, then
per horizon ``min_ade_3s, min_fde_3s, miss_3s, overlap_3s, best_mode_3s,
best_mode_probability_3s`` (empty where not measured), then ``mode_probability_0..K-1``.
Mode indices count the modes as evaluated (sorted by score, the first six).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from golfer.atomic import atomic_path
from golfer.constants import ObjectType
from golfer.errors import DataError
from golfer.metrics.config import REPORTED_OBJECT_TYPES
from golfer.metrics.measurements import GroupMeasurements
from golfer.metrics.trajectory_type import TrajectoryType

PER_HORIZON = ("min_ade", "min_fde", "miss", "overlap", "best_mode", "best_mode_probability")
"""Per-horizon CSV columns, each suffixed with the horizon name (``min_ade_3s``)."""


@dataclass(frozen=True, eq=False)
class TargetMetrics:
    """One row per evaluated target; NaN (or -1 for ``best_mode``) where not measured.

    Attributes:
        scenario_ids: (R,) unicode.
        track_ids: (R,) int64.
        object_types: (R,) int64 :class:`~golfer.constants.ObjectType` of the target.
        trajectory_types: (R,) int64 :class:`TrajectoryType` of the ground truth (mAP bucket),
            -1 when unclassifiable.
        time_names: (S,) horizon labels, e.g. ``("3s", "5s", "8s")``.
        min_ade, min_fde: (R, S) float64 metres.
        miss: (R, S) float64, 1.0 when no mode matches the ground truth, 0.0 when one does.
        overlap: (R, S) float64, 1.0 when the most likely mode overlaps another agent.
        best_mode: (R, S) int64 mode with the smallest displacement at the horizon.
        best_mode_probability: (R, S) float64 its probability.
        mode_probabilities: (R, K) float64 scores normalised over the counted modes.
    """

    scenario_ids: np.ndarray
    track_ids: np.ndarray
    object_types: np.ndarray
    trajectory_types: np.ndarray
    time_names: tuple[str, ...]
    min_ade: np.ndarray
    min_fde: np.ndarray
    miss: np.ndarray
    overlap: np.ndarray
    best_mode: np.ndarray
    best_mode_probability: np.ndarray
    mode_probabilities: np.ndarray

    def __post_init__(self) -> None:
        r, s = len(self.scenario_ids), len(self.time_names)
        for name in ("track_ids", "object_types", "trajectory_types"):
            if getattr(self, name).shape != (r,):
                raise ValueError(f"{name}: expected ({r},)")
        for name in PER_HORIZON:
            if getattr(self, name).shape != (r, s):
                raise ValueError(f"{name}: expected ({r}, {s})")
        if self.mode_probabilities.ndim != 2 or len(self.mode_probabilities) != r:
            raise ValueError(f"mode_probabilities: expected ({r}, K)")

    @property
    def num_targets(self) -> int:
        return len(self.scenario_ids)

    @classmethod
    def empty(cls, time_names: tuple[str, ...], num_modes: int = 0) -> TargetMetrics:
        s = len(time_names)
        nan = np.zeros((0, s), np.float64)
        return cls(
            scenario_ids=np.zeros(0, "U1"),
            track_ids=np.zeros(0, np.int64),
            object_types=np.zeros(0, np.int64),
            trajectory_types=np.zeros(0, np.int64),
            time_names=time_names,
            min_ade=nan,
            min_fde=nan,
            miss=nan,
            overlap=nan,
            best_mode=np.zeros((0, s), np.int64),
            best_mode_probability=nan,
            mode_probabilities=np.zeros((0, num_modes), np.float64),
        )

    @classmethod
    def concatenate(cls, parts: list[TargetMetrics], time_names: tuple[str, ...]) -> TargetMetrics:
        """Rows of all ``parts`` in order; modes padded with NaN to the largest K."""
        if not parts:
            return cls.empty(time_names)
        k = max(p.mode_probabilities.shape[1] for p in parts)
        probs = [
            np.pad(
                p.mode_probabilities,
                ((0, 0), (0, k - p.mode_probabilities.shape[1])),
                constant_values=np.nan,
            )
            for p in parts
        ]
        return cls(
            scenario_ids=np.concatenate([p.scenario_ids for p in parts]),
            track_ids=np.concatenate([p.track_ids for p in parts]),
            object_types=np.concatenate([p.object_types for p in parts]),
            trajectory_types=np.concatenate([p.trajectory_types for p in parts]),
            time_names=time_names,
            **{n: np.concatenate([getattr(p, n) for p in parts]) for n in PER_HORIZON},
            mode_probabilities=np.concatenate(probs),
        )

    def aggregate(self) -> dict[str, np.ndarray]:
        """(types x horizons,) float32 ``min_ade``, ``min_fde``, ``miss_rate``, ``overlap_rate``
        laid out as :class:`~golfer.metrics.MotionMetricsResult` (reported types, type-major)."""
        out = {}
        for name, src in (
            ("min_ade", self.min_ade),
            ("min_fde", self.min_fde),
            ("miss_rate", self.miss),
            ("overlap_rate", self.overlap),
        ):
            grid = np.zeros((len(REPORTED_OBJECT_TYPES), len(self.time_names)), np.float32)
            for i, t in enumerate(REPORTED_OBJECT_TYPES):
                rows = src[self.object_types == int(t)]
                if not len(rows):
                    grid[i] = -1.0
                    continue
                ok = ~np.isnan(rows)
                sums = np.where(ok, rows, 0.0).sum(axis=0)
                grid[i] = np.where(ok.any(axis=0), sums / np.maximum(ok.sum(axis=0), 1), 0.0)
            out[name] = grid.reshape(-1)
        return out

    def calibration(self, bins: int = 10) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reliability of the mode probabilities at the longest horizon.

        Every counted mode of every target measured there is one sample: its probability, and
        whether it is the best mode (closest to the ground truth). Exactly one mode per target is,
        so well calibrated probabilities match the observed frequency in each probability bin.

        Returns:
            (bins,) mean predicted probability, (bins,) observed frequency (NaN where empty),
            (bins,) int64 number of samples.
        """
        best = self.best_mode[:, -1]
        rows = best >= 0
        probs = self.mode_probabilities[rows]  # (R', K)
        hit = np.arange(probs.shape[1])[None, :] == best[rows][:, None]
        ok = ~np.isnan(probs)
        p, h = probs[ok], hit[ok]
        idx = np.clip((p * bins).astype(np.int64), 0, bins - 1)
        counts = np.bincount(idx, minlength=bins)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_p = np.bincount(idx, weights=p, minlength=bins) / counts
            observed = np.bincount(idx, weights=h.astype(np.float64), minlength=bins) / counts
        return mean_p, observed, counts

    def write_csv(self, path: str | Path) -> Path:
        """Write the table as CSV (atomically); see the module docstring for the columns."""
        k = self.mode_probabilities.shape[1]
        header = ["scenario_id", "track_id", "object_type", "trajectory_type"]
        header += [f"{n}_{t}" for t in self.time_names for n in PER_HORIZON]
        header += [f"mode_probability_{i}" for i in range(k)]
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            for r in range(self.num_targets):
                row: list[str] = [
                    str(self.scenario_ids[r]),
                    str(int(self.track_ids[r])),
                    _type_name(int(self.object_types[r])),
                    _trajectory_name(int(self.trajectory_types[r])),
                ]
                for s in range(len(self.time_names)):
                    row += [_fmt(getattr(self, n)[r, s]) for n in PER_HORIZON]
                row += [_fmt(v) for v in self.mode_probabilities[r]]
                w.writerow(row)
        return Path(path)

    @classmethod
    def read_csv(cls, path: str | Path) -> TargetMetrics:
        """Inverse of :meth:`write_csv` (values as written: 6 significant digits)."""
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        if not rows or rows[0][:4] != ["scenario_id", "track_id", "object_type", "trajectory_type"]:
            raise DataError(f"{path}: not a per-target CSV (header {rows[0][:4] if rows else []})")
        header, body = rows[0], rows[1:]
        times = tuple(c[len("min_ade_") :] for c in header if c.startswith("min_ade_"))
        col = {name: i for i, name in enumerate(header)}
        k = sum(c.startswith("mode_probability_") for c in header)
        try:

            def grid(name: str) -> np.ndarray:
                idx = [col[f"{name}_{t}"] for t in times]
                return np.array([[_parse(r[i]) for i in idx] for r in body], np.float64)

            probs = [[_parse(r[col[f"mode_probability_{i}"]]) for i in range(k)] for r in body]
            best = grid("best_mode")
            return cls(
                scenario_ids=np.array([r[0] for r in body], dtype=str),
                track_ids=np.array([int(r[1]) for r in body], np.int64),
                object_types=np.array([int(ObjectType[r[2].upper()]) for r in body], np.int64),
                trajectory_types=np.array([_trajectory_value(r[3]) for r in body], np.int64),
                time_names=times,
                min_ade=grid("min_ade").reshape(len(body), len(times)),
                min_fde=grid("min_fde").reshape(len(body), len(times)),
                miss=grid("miss").reshape(len(body), len(times)),
                overlap=grid("overlap").reshape(len(body), len(times)),
                best_mode=np.where(np.isnan(best), -1, best)
                .astype(np.int64)
                .reshape(-1, len(times)),
                best_mode_probability=grid("best_mode_probability").reshape(len(body), len(times)),
                mode_probabilities=np.array(probs, np.float64).reshape(len(body), k),
            )
        except (KeyError, ValueError, IndexError) as exc:
            raise DataError(f"{path}: malformed per-target CSV ({exc})") from None


def target_metrics(
    m: GroupMeasurements,
    scenario_ids: np.ndarray,
    track_ids: np.ndarray,
    time_names: tuple[str, ...],
) -> TargetMetrics:
    """Rows of the G groups of one batch (single-agent groups: the motion challenge).

    Args:
        m: measurements of the batch (:func:`golfer.metrics.measurements.measure_groups`).
        scenario_ids, track_ids: (G,) of each group, in the measurements' group order.
        time_names: the config's horizon labels.
    """
    g = m.object_type.shape[0]
    if scenario_ids.shape != (g,) or track_ids.shape != (g,):
        raise ValueError(f"scenario_ids, track_ids: expected ({g},) each")
    scores = m.scores.astype(np.float64)
    total = scores.sum(axis=1, keepdims=True)
    k = scores.shape[1]
    probs = np.where(total > 0, scores / np.where(total > 0, total, 1.0), 1.0 / max(k, 1))
    best = np.where(m.measured, m.best_mode, -1)
    best_p = np.where(m.measured, np.take_along_axis(probs, np.maximum(best, 0), axis=1), np.nan)
    return TargetMetrics(
        scenario_ids=np.asarray(scenario_ids, dtype=str),
        track_ids=np.asarray(track_ids, np.int64),
        object_types=m.object_type.astype(np.int64),
        trajectory_types=m.bucket.astype(np.int64),
        time_names=tuple(time_names),
        min_ade=np.where(m.ade_measured, m.min_ade, np.nan),
        min_fde=np.where(m.fde_measured, m.min_fde, np.nan),
        miss=np.where(m.measured, m.miss.astype(np.float64), np.nan),
        overlap=m.overlap.astype(np.float64),
        best_mode=best.astype(np.int64),
        best_mode_probability=best_p,
        mode_probabilities=probs,
    )


def _fmt(value: float) -> str:
    v = float(value)
    if math.isnan(v):
        return ""
    return str(int(v)) if v.is_integer() and abs(v) < 1e9 else f"{v:.6g}"


def _parse(text: str) -> float:
    return float(text) if text else math.nan


def _type_name(value: int) -> str:
    try:
        return ObjectType(value).name.lower()
    except ValueError:
        return str(value)


def _trajectory_name(value: int) -> str:
    return TrajectoryType(value).name.lower() if value >= 0 else ""


def _trajectory_value(text: str) -> int:
    return int(TrajectoryType[text.upper()]) if text else -1
