"""Evaluation of golfer :class:`~golfer.predictions.Predictions` against WOMD scenarios.

Each scenario becomes one batch row of official-op inputs: every track's ground truth (x, y,
length, width, heading, velocity) at 91 steps, and one prediction group per required track
(``tracks_to_predict``, the motion challenge's marginal groups, N = 1). Predicted 10 Hz futures
(track steps 11..90) are subsampled at track steps 15, 20, ..., 90. Scenarios are processed in
chunks and only the accumulator state is kept, so thousands of scenarios stream through.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from golfer.errors import DataError
from golfer.metrics.accumulator import MotionMetricsAccumulator
from golfer.metrics.config import CHALLENGE_CONFIG, MetricsConfig
from golfer.metrics.measurements import measure_groups, validate_op_inputs
from golfer.metrics.per_target import TargetMetrics, target_metrics
from golfer.metrics.result import TABLE_LEGEND, LeaderboardSummary, MotionMetricsResult
from golfer.predictions import Predictions
from golfer.scenario import Scenario

_MAX_LISTED_MISSING = 20


@dataclass(frozen=True, eq=False)
class EvaluationResult:
    """Metrics of predictions over scenarios.

    Attributes:
        metrics: per-breakdown arrays (see :class:`MotionMetricsResult`).
        num_scenarios: scenarios evaluated.
        num_targets: prediction groups evaluated (required tracks).
        num_missing: required tracks without predictions that were skipped (``allow_missing``).
        accumulator: the state behind ``metrics``; merge it across processes with
            :func:`~golfer.metrics.distributed.all_gather_accumulator` and call ``result()`` for the global metrics.
        targets: one row per evaluated target (``per_target=True``), else None.
    """

    metrics: MotionMetricsResult
    num_scenarios: int
    num_targets: int
    num_missing: int
    accumulator: MotionMetricsAccumulator
    targets: TargetMetrics | None = None

    @property
    def breakdown_names(self) -> tuple[str, ...]:
        return self.metrics.breakdown_names

    @property
    def min_ade(self) -> np.ndarray:
        return self.metrics.min_ade

    @property
    def min_fde(self) -> np.ndarray:
        return self.metrics.min_fde

    @property
    def miss_rate(self) -> np.ndarray:
        return self.metrics.miss_rate

    @property
    def overlap_rate(self) -> np.ndarray:
        return self.metrics.overlap_rate

    @property
    def mean_average_precision(self) -> np.ndarray:
        return self.metrics.mean_average_precision

    @property
    def soft_mean_average_precision(self) -> np.ndarray:
        return self.metrics.soft_mean_average_precision

    @property
    def summary(self) -> LeaderboardSummary:
        return self.metrics.summary

    def format_table(self) -> str:
        """Per-breakdown table, the leaderboard averages, and the counts."""
        counts = f"{self.num_scenarios} scenarios, {self.num_targets} targets"
        if self.num_missing:
            counts += f", {self.num_missing} required tracks without predictions skipped"
        tables = f"{self.metrics.format_table()}\n\n{self.summary.format_table()}"
        return f"{tables}\n{counts}\n\n{TABLE_LEGEND}"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the per-breakdown arrays, ``summary`` and the counts."""
        out = self.metrics.to_dict()
        out.update(
            num_scenarios=self.num_scenarios,
            num_targets=self.num_targets,
            num_missing=self.num_missing,
        )
        return out


def evaluate_predictions(
    predictions: Predictions,
    scenarios: Iterable[Scenario],
    config: MetricsConfig = CHALLENGE_CONFIG,
    *,
    allow_missing: bool = False,
    chunk_size: int = 32,
    progress: bool = False,
    per_target: bool = False,
) -> EvaluationResult:
    """WOMD metrics of ``predictions`` over ``scenarios`` (which must hold the ground-truth future).

    Only the first ``config.max_predictions`` modes of each target count (by index, as the
    official metrics: sort modes by score first if that is what you mean). Predictions of
    tracks that are not required, or of other scenarios, are ignored.

    Args:
        predictions: world-frame 10 Hz predictions (track steps 11..90).
        scenarios: scenarios with all 91 steps (training or validation split).
        config: metric configuration.
        allow_missing: skip required tracks without predictions instead of failing.
        chunk_size: scenarios per vectorised batch.
        progress: show progress on stderr (:mod:`golfer.progress`).
        per_target: also keep one row per target (``EvaluationResult.targets``).

    Raises:
        DataError: a scenario has no future (testing split) or is malformed, required
            (scenario_id, track_id) pairs have no predictions (all listed, up to 20), or there is
            no scenario at all.
    """
    if chunk_size < 1:
        raise ValueError(f"chunk_size: expected >= 1, got {chunk_size}")
    run = _Evaluation.start(predictions, config, per_target=per_target)
    for scenario in _progress(scenarios, progress):
        _add_scenario(run, scenario, allow_missing=allow_missing, chunk_size=chunk_size)
    _check_covered(run, predictions)
    run.add_chunk()
    parts = run.parts
    return EvaluationResult(
        metrics=run.accumulator.result(),
        num_scenarios=run.num_scenarios,
        num_targets=run.num_targets,
        num_missing=run.num_missing,
        accumulator=run.accumulator,
        targets=None if parts is None else TargetMetrics.concatenate(parts, config.time_names()),
    )


@dataclass(eq=False)
class _Evaluation:
    """The state of one :func:`evaluate_predictions` run over its scenarios.

    Attributes:
        traj_2hz: (N, K, P, 2) the predictions at the metrics' 2 Hz steps.
        scores: (N, K) their scores.
        lookup: (scenario_id, track_id) -> prediction row.
        accumulator: the metrics of the chunks added so far.
        parts: per-target rows of the chunks added so far (None: not asked for).
        chunk: scenarios waiting to be measured, with the prediction row of each required track.
        missing: required (scenario_id, track_id) pairs without a prediction.
        data_ids: scenario ids of the data.
    """

    traj_2hz: np.ndarray
    scores: np.ndarray
    lookup: dict[tuple[str, int], int]
    accumulator: MotionMetricsAccumulator
    parts: list[TargetMetrics] | None
    chunk: list[tuple[Scenario, np.ndarray]] = field(default_factory=list)
    missing: list[tuple[str, int]] = field(default_factory=list)
    data_ids: set[str] = field(default_factory=set)
    num_scenarios: int = 0
    num_targets: int = 0
    num_missing: int = 0

    @classmethod
    def start(
        cls, predictions: Predictions, config: MetricsConfig, *, per_target: bool
    ) -> _Evaluation:
        fut = _future_indices(config, predictions)
        rows = zip(predictions.scenario_ids.tolist(), predictions.track_ids.tolist())
        return cls(
            traj_2hz=predictions.trajectories_xy[:, :, fut],  # subsampled once
            scores=predictions.scores,
            lookup={key: row for row, key in enumerate(rows)},
            accumulator=MotionMetricsAccumulator(config),
            parts=[] if per_target else None,
        )

    def add_chunk(self) -> None:
        """Measure the waiting scenarios."""
        if self.chunk:
            _add_chunk(self.accumulator, self.chunk, self.traj_2hz, self.scores, self.parts)
            self.chunk = []


def _add_scenario(
    run: _Evaluation, scenario: Scenario, *, allow_missing: bool, chunk_size: int
) -> None:
    """Check ``scenario``, find its targets' predictions, and measure each full chunk."""
    _check_scenario(scenario, run.accumulator.config)
    run.data_ids.add(scenario.scenario_id)
    rows, absent = _target_rows(scenario, run.lookup)
    run.num_scenarios += 1
    if absent:
        if not allow_missing:
            run.missing.extend((scenario.scenario_id, t) for t in absent)
            return
        run.num_missing += len(absent)
    if run.missing:
        return  # already failing: only collect the other missing pairs
    run.num_targets += int((rows >= 0).sum())
    run.chunk.append((scenario, rows))
    if len(run.chunk) >= chunk_size:
        run.add_chunk()


def _check_covered(run: _Evaluation, predictions: Predictions) -> None:
    """DataError unless the data had scenarios and every required target a prediction."""
    if run.num_scenarios == 0:
        raise DataError("no scenarios to evaluate")
    no_match = _no_match(predictions, run.data_ids, run.num_scenarios)
    if run.missing:
        listed = ", ".join(f"({s}, {t})" for s, t in run.missing[:_MAX_LISTED_MISSING])
        more = len(run.missing) - _MAX_LISTED_MISSING
        raise DataError(
            f"predictions do not cover {len(run.missing)} required (scenario_id, track_id) "
            f"pairs: {listed}{f' and {more} more' if more > 0 else ''}"
            + (f"; {no_match}" if no_match else "")
        )
    if run.num_targets == 0:
        # With allow_missing everything may have been skipped: a table of '-' is no answer.
        raise DataError(
            "no required target of the data has a prediction, nothing to evaluate"
            + (f"; {no_match}" if no_match else "")
        )


def _no_match(predictions: Predictions, data_ids: set[str], num_scenarios: int) -> str:
    """A sentence when no scenario of ``predictions`` is in the data (wrong file or split)."""
    predicted = set(predictions.scenario_ids.tolist())
    if predicted & data_ids:
        return ""
    example = sorted(predicted)[0] if predicted else "none"
    return (
        f"no scenario id matched at all: the predictions hold {len(predicted)} scenario(s) "
        f"(e.g. {example}), none of them among the {num_scenarios} of the data "
        "(predictions of another file or split?)"
    )


def _progress(scenarios: Iterable[Scenario], enabled: bool) -> Iterator[Scenario]:
    from golfer.progress import progress

    yield from progress(scenarios, desc="evaluate", unit="scenario", enabled=enabled)


def _future_indices(config: MetricsConfig, predictions: Predictions) -> np.ndarray:
    """(P,) indices into the predictions' future axis (track steps 11..) of the 2 Hz points."""
    idx = config.prediction_track_steps() - (config.current_step + 1)
    steps = predictions.trajectories_xy.shape[2]
    if idx.min() < 0 or idx.max() >= steps:
        raise DataError(
            f"predictions cover {steps} future steps; the metrics config needs track steps "
            f"{config.current_step + 1 + idx.min()}..{config.current_step + 1 + idx.max()}"
        )
    return idx


def _check_scenario(scenario: Scenario, config: MetricsConfig) -> None:
    sid = scenario.scenario_id
    if scenario.num_steps < config.num_track_steps:
        raise DataError(
            f"scenario {sid}: {scenario.num_steps} steps, the metrics need "
            f"{config.num_track_steps} with the ground-truth future (a testing-split scenario "
            "has no future to evaluate against)"
        )
    if scenario.num_steps != config.num_track_steps:
        raise DataError(
            f"scenario {sid}: {scenario.num_steps} steps, expected {config.num_track_steps}"
        )
    if scenario.current_time_index != config.current_step:
        raise DataError(
            f"scenario {sid}: current_time_index {scenario.current_time_index}, "
            f"the metrics config expects {config.current_step}"
        )
    ttp = scenario.tracks_to_predict
    if ttp.size:
        if len(np.unique(ttp)) != ttp.size:
            raise DataError(f"scenario {sid}: tracks_to_predict lists a track twice")
        never = ~scenario.tracks.valid[ttp].any(axis=-1)
        if never.any():
            raise DataError(
                f"scenario {sid}: required track {int(scenario.tracks.ids[ttp[never][0]])} "
                "is invalid at every step"
            )


def _target_rows(
    scenario: Scenario, lookup: dict[tuple[str, int], int]
) -> tuple[np.ndarray, list[int]]:
    """Prediction row of each required track (-1 where missing) and the missing track ids."""
    ids = scenario.tracks.ids[scenario.tracks_to_predict].tolist()
    sid = scenario.scenario_id
    rows = np.array([lookup.get((sid, t), -1) for t in ids], dtype=np.int64)
    return rows, [t for t, r in zip(ids, rows.tolist()) if r < 0]


def _add_chunk(
    acc: MotionMetricsAccumulator,
    chunk: list[tuple[Scenario, np.ndarray]],
    traj_2hz: np.ndarray,
    scores: np.ndarray,
    parts: list[TargetMetrics] | None,
) -> None:
    """Pad the chunk's scenarios into one op-style batch and add it (and its rows to ``parts``)."""
    b = len(chunk)
    a = max(s.tracks.num_tracks for s, _ in chunk)
    m = max(int((rows >= 0).sum()) for _, rows in chunk)
    if m == 0 or a == 0:
        return
    t = chunk[0][0].num_steps
    gt = np.zeros((b, a, t, 7), np.float64)
    valid = np.zeros((b, a, t), bool)
    otype = np.zeros((b, a), np.int64)
    idx = np.zeros((b, m, 1), np.int64)
    mask = np.zeros((b, m, 1), bool)
    pred_rows = np.zeros((b, m), np.int64)
    sids: list[str] = []
    tids: list[int] = []
    for i, (scenario, rows) in enumerate(chunk):
        tr = scenario.tracks
        n = tr.num_tracks
        gt[i, :n] = np.stack(
            [tr.x, tr.y, tr.length, tr.width, tr.heading, tr.velocity_x, tr.velocity_y], axis=-1
        )
        valid[i, :n] = tr.valid
        otype[i, :n] = tr.object_types
        keep = rows >= 0
        r = int(keep.sum())
        idx[i, :r, 0] = scenario.tracks_to_predict[keep]
        mask[i, :r, 0] = True
        pred_rows[i, :r] = rows[keep]
        sids += [scenario.scenario_id] * r  # groups are measured in (scenario, slot) order
        tids += tr.ids[idx[i, :r, 0]].tolist()
    traj = traj_2hz[pred_rows]  # (B, M, K, P, 2)
    inputs = validate_op_inputs(
        traj[:, :, :, None], scores[pred_rows], gt, valid, idx, mask, otype, acc.config
    )
    measured = measure_groups(inputs, acc.config)
    acc.add_measurements(measured)
    if parts is not None:
        parts.append(
            target_metrics(measured, np.array(sids), np.array(tids), acc.config.time_names())
        )
