"""Streaming, batch-independent accumulation of the motion metrics.

minADE, minFDE, miss rate and overlap rate are means over groups, so sums and counts per
(object type, step) suffice. mAP and soft mAP need every (confidence, true-positive) sample of a
bucket before the precision/recall curve is computed; the accumulator keeps them all (17 bytes
per sample, at most 612 bytes per group with 6 modes, 3 steps and both kinds) and computes AP
only in :meth:`result`. Hence the result is the same however the data is batched, ordered or
split across processes (:meth:`merge`, :func:`golfer.metrics.distributed.all_gather_accumulator`).
The official op, in contrast, computes AP per call, so averaging its per-batch outputs gives
different numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from golfer.constants import NUM_OBJECT_TYPES
from golfer.metrics.average_precision import bucketed_average_precision
from golfer.metrics.config import CHALLENGE_CONFIG, REPORTED_OBJECT_TYPES, MetricsConfig
from golfer.metrics.measurements import GroupMeasurements, measure_groups, validate_op_inputs
from golfer.metrics.result import MotionMetricsResult
from golfer.metrics.trajectory_type import NUM_TRAJECTORY_TYPES

_MEANS = ("ade", "fde", "miss", "overlap")
_SAMPLE_KINDS = ("map", "soft")


@dataclass
class _Samples:
    """Growing list of mAP samples: bucket key, confidence and TP flag per sample."""

    keys: list[np.ndarray] = field(default_factory=list)
    scores: list[np.ndarray] = field(default_factory=list)
    is_tp: list[np.ndarray] = field(default_factory=list)

    def add(self, keys: np.ndarray, scores: np.ndarray, is_tp: np.ndarray) -> None:
        if keys.size:
            self.keys.append(keys.astype(np.int64, copy=False))
            self.scores.append(scores.astype(np.float64, copy=False))
            self.is_tp.append(is_tp.astype(bool, copy=False))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if len(self.keys) > 1:  # compact, so repeated result() calls stay cheap
            self.keys = [np.concatenate(self.keys)]
            self.scores = [np.concatenate(self.scores)]
            self.is_tp = [np.concatenate(self.is_tp)]
        if not self.keys:
            return np.zeros(0, np.int64), np.zeros(0, np.float64), np.zeros(0, bool)
        return self.keys[0], self.scores[0], self.is_tp[0]


class MotionMetricsAccumulator:
    """Accumulates official-op style batches; :meth:`result` gives the metrics of all of them.

    Example::

        acc = MotionMetricsAccumulator()
        for batch in batches:
            acc.update(**batch)  # the arguments of :func:`golfer.metrics.motion_metrics`
        result = acc.result()
    """

    def __init__(self, config: MetricsConfig = CHALLENGE_CONFIG) -> None:
        if not isinstance(config, MetricsConfig):
            raise TypeError(f"config: expected a MetricsConfig, got {type(config).__name__}")
        self.config = config
        s = len(config.step_configurations)
        self._num_steps = s
        self.group_count = np.zeros(NUM_OBJECT_TYPES, np.int64)
        self.sums = {name: np.zeros((NUM_OBJECT_TYPES, s), np.float64) for name in _MEANS}
        self.counts = {name: np.zeros((NUM_OBJECT_TYPES, s), np.int64) for name in _MEANS}
        self.num_trajectories = np.zeros((NUM_OBJECT_TYPES, s, NUM_TRAJECTORY_TYPES), np.int64)
        self._samples = {kind: _Samples() for kind in _SAMPLE_KINDS}

    # --- adding data ---------------------------------------------------------------------------
    def update(
        self,
        prediction_trajectory: Any,
        prediction_score: Any,
        ground_truth_trajectory: Any,
        ground_truth_is_valid: Any,
        prediction_ground_truth_indices: Any,
        prediction_ground_truth_indices_mask: Any,
        object_type: Any,
    ) -> None:
        """Add one batch in the official op's layout (see :func:`golfer.metrics.motion_metrics`).

        Raises:
            ValueError: naming the argument, for wrong shapes, dtypes or values.
        """
        inputs = validate_op_inputs(
            prediction_trajectory,
            prediction_score,
            ground_truth_trajectory,
            ground_truth_is_valid,
            prediction_ground_truth_indices,
            prediction_ground_truth_indices_mask,
            object_type,
            self.config,
        )
        self.add_measurements(measure_groups(inputs, self.config))

    def add_measurements(self, m: GroupMeasurements) -> None:
        """Add groups measured by :func:`golfer.metrics.measurements.measure_groups`."""
        s = self._num_steps
        g = m.object_type.shape[0]
        if g == 0:
            return
        self.group_count += np.bincount(m.object_type, minlength=NUM_OBJECT_TYPES)
        cell = m.object_type[:, None] * s + np.arange(s)[None, :]  # (G, S) flat (type, step)
        size = NUM_OBJECT_TYPES * s
        values = {
            "ade": (m.min_ade, m.ade_measured),
            "fde": (m.min_fde, m.fde_measured),
            "miss": (m.miss.astype(np.float64), m.measured),
            "overlap": (m.overlap.astype(np.float64), np.ones_like(m.overlap)),
        }
        for name, (value, ok) in values.items():
            w = np.bincount(cell[ok], weights=value[ok], minlength=size)
            self.sums[name] += w.reshape(NUM_OBJECT_TYPES, s)
            self.counts[name] += np.bincount(cell[ok], minlength=size).reshape(NUM_OBJECT_TYPES, s)

        # mAP samples of measured, classifiable groups, keyed by (type, step, bucket).
        counted = m.measured & (m.bucket >= 0)[:, None]  # (G, S)
        key = cell * NUM_TRAJECTORY_TYPES + np.clip(m.bucket, 0, None)[:, None]  # (G, S)
        self.num_trajectories += np.bincount(
            key[counted], minlength=size * NUM_TRAJECTORY_TYPES
        ).reshape(self.num_trajectories.shape)
        kc = m.scores.shape[1]
        take = np.broadcast_to(counted[:, None, :], (g, kc, s))  # (G, Kc, S)
        key_k = np.broadcast_to(key[:, None, :], (g, kc, s))
        score_k = np.broadcast_to(m.scores[:, :, None], (g, kc, s))
        self._samples["map"].add(key_k[take], score_k[take], m.is_first_match[take])
        soft = take & (~m.is_match | m.is_first_match)  # later matches are dropped, not FPs
        self._samples["soft"].add(key_k[soft], score_k[soft], m.is_first_match[soft])

    def merge(self, other: MotionMetricsAccumulator) -> MotionMetricsAccumulator:
        """Add everything ``other`` holds into this accumulator (in place) and return self."""
        if other.config != self.config:
            raise ValueError("other: accumulators with different configs cannot be merged")
        self.group_count += other.group_count
        for name in _MEANS:
            self.sums[name] += other.sums[name]
            self.counts[name] += other.counts[name]
        self.num_trajectories += other.num_trajectories
        for kind in _SAMPLE_KINDS:
            self._samples[kind].add(*other._samples[kind].arrays())
        return self

    @property
    def num_groups(self) -> int:
        """Groups added so far, of every object type."""
        return int(self.group_count.sum())

    # --- (de)serialisation for process groups --------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        """Plain numpy arrays holding the whole state (for gathering across processes)."""
        state: dict[str, np.ndarray] = {
            "group_count": self.group_count.copy(),
            "num_trajectories": self.num_trajectories.copy(),
        }
        for name in _MEANS:
            state[f"sum_{name}"] = self.sums[name].copy()
            state[f"count_{name}"] = self.counts[name].copy()
        for kind in _SAMPLE_KINDS:
            keys, scores, is_tp = self._samples[kind].arrays()
            state[f"{kind}_keys"], state[f"{kind}_scores"], state[f"{kind}_is_tp"] = (
                keys.copy(),
                scores.copy(),
                is_tp.copy(),
            )
        return state

    @classmethod
    def from_state_dict(
        cls, state: dict[str, np.ndarray], config: MetricsConfig = CHALLENGE_CONFIG
    ) -> MotionMetricsAccumulator:
        """Inverse of :meth:`state_dict` (the config is not part of the state)."""
        acc = cls(config)
        try:
            if state["group_count"].shape != acc.group_count.shape:
                raise ValueError("group_count has the wrong shape")
            if state["num_trajectories"].shape != acc.num_trajectories.shape:
                raise ValueError("num_trajectories does not match the config's steps")
            acc.group_count += state["group_count"]
            acc.num_trajectories += state["num_trajectories"]
            for name in _MEANS:
                acc.sums[name] += state[f"sum_{name}"]
                acc.counts[name] += state[f"count_{name}"]
            for kind in _SAMPLE_KINDS:
                acc._samples[kind].add(
                    np.asarray(state[f"{kind}_keys"]),
                    np.asarray(state[f"{kind}_scores"]),
                    np.asarray(state[f"{kind}_is_tp"]),
                )
        except (KeyError, ValueError) as exc:
            raise ValueError(f"state: not a MotionMetricsAccumulator state ({exc})") from None
        return acc

    # --- results -------------------------------------------------------------------------------
    def result(self) -> MotionMetricsResult:
        """Metrics over everything added so far, with the official -1 / 0.0 conventions."""
        s = self._num_steps
        shape = (NUM_OBJECT_TYPES, s)
        means = {
            name: np.where(
                self.counts[name] > 0,
                self.sums[name] / np.maximum(self.counts[name], 1),
                0.0,
            )
            for name in _MEANS
        }
        flat_pos = self.num_trajectories.reshape(-1)
        maps = {}
        for kind in _SAMPLE_KINDS:
            ap = bucketed_average_precision(*self._samples[kind].arrays(), flat_pos)
            ap = ap.reshape(*shape, NUM_TRAJECTORY_TYPES)
            has = ~np.isnan(ap)
            n = has.sum(axis=-1)
            maps[kind] = np.where(n > 0, np.where(has, ap, 0.0).sum(axis=-1) / np.maximum(n, 1), 0)

        rows = np.array([int(t) for t in REPORTED_OBJECT_TYPES])
        absent = self.group_count[rows] == 0  # (types,)

        def out(grid: np.ndarray) -> np.ndarray:
            v = grid[rows].astype(np.float32)
            v[absent] = -1.0
            return v.reshape(-1)

        return MotionMetricsResult(
            min_ade=out(means["ade"]),
            min_fde=out(means["fde"]),
            miss_rate=out(means["miss"]),
            overlap_rate=out(means["overlap"]),
            mean_average_precision=out(maps["map"]),
            soft_mean_average_precision=out(maps["soft"]),
            breakdown_names=self.config.breakdown_names(),
            type_names=self.config.type_names(),
            time_names=self.config.time_names(),
        )
