"""Periodic validation: loss and the WOMD leaderboard summary on scenarios, shared out over ranks.

Each rank predicts every W-th validation scenario with the shared :func:`~golfer.model.step.step`
and streams its predictions into a :class:`~golfer.metrics.MotionMetricsAccumulator`, chunk by
chunk of scenarios as soon as all their targets are predicted; the ranks' accumulators are then
all-gathered. Nothing is sent to rank 0 and no scenario is read twice. The result does not depend
on the number of ranks (mAP pools every prediction of a bucket before computing AP; the means
agree to float rounding), and in one process it equals ``golfer evaluate`` of the predictions.
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Iterator
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from golfer.data import iter_scenario_batches
from golfer.errors import DataError
from golfer.experiment.config import ExperimentConfig
from golfer.metrics import (
    LEADERBOARD_KEYS,
    LeaderboardSummary,
    MotionMetricsAccumulator,
    all_gather_accumulator,
    evaluate_predictions,
)
from golfer.model.step import step
from golfer.predict.inference import output_to_predictions
from golfer.predictions import Predictions
from golfer.scenario import Scenario
from golfer.train.distributed import (
    DistContext,
    all_reduce_sum,
)


@dataclass(frozen=True)
class ValidationResult:
    """Validation of one model state.

    Attributes:
        summary: the leaderboard summary (``soft_map``, ``map``, ``min_ade``, ``min_fde``,
            ``miss_rate``, ``overlap_rate``), the same on every rank.
        loss: mean validation loss (fully masked goal) over the targets with a future.
        num_scenarios: scenarios validated (all ranks).
        num_targets: targets predicted (all ranks).
    """

    summary: dict[str, float]
    loss: float
    num_scenarios: int
    num_targets: int

    def to_dict(self) -> dict[str, float]:
        return {
            **self.summary,
            "loss": self.loss,
            "num_scenarios": float(self.num_scenarios),
            "num_targets": float(self.num_targets),
        }

    def format_line(self) -> str:
        shown = " ".join(
            f"{k} {self.summary[k]:.4f}" for k in LEADERBOARD_KEYS if k in self.summary
        )
        return f"{shown} loss {self.loss:.4f} ({self.num_targets} targets)"


def _scenarios(config: ExperimentConfig, rank: int = 0, world_size: int = 1) -> Iterator[Scenario]:
    """Validation scenarios with global index ``i % world_size == rank`` among the first
    ``val_max_scenarios`` (records of other ranks are skipped without being parsed)."""
    from golfer.io import expand_paths, read_scenarios

    tc = config.train
    assert tc.val_data
    paths = expand_paths(tc.val_data)
    scenarios: Iterator[Scenario] = iter(
        read_scenarios(paths, shard_index=rank, num_shards=world_size)
    )
    if tc.val_max_scenarios:
        scenarios = itertools.islice(scenarios, len(range(rank, tc.val_max_scenarios, world_size)))
    return scenarios


def _summary_dict(summary: LeaderboardSummary) -> dict[str, float]:
    """The six averages (``to_dict`` also holds the per-type and per-horizon tables)."""
    return {k: float(v) for k, v in summary.to_dict().items() if isinstance(v, (int, float))}


_CHUNK_SCENARIOS = 32
"""Scenarios per evaluation chunk: the chunk size of :func:`evaluate_predictions`, so that one
process accumulates exactly what an evaluation of all its predictions at once would."""


class _StreamingEvaluation:
    """The scenarios a rank reads and the predictions of their targets, evaluated in chunks."""

    def __init__(self) -> None:
        self.accumulator = MotionMetricsAccumulator()
        self.num_scenarios = 0
        self.num_targets = 0
        self._scenarios: list[Scenario] = []
        self._parts: list[Predictions] = []

    def record(self, scenarios: Iterator[Scenario]) -> Iterator[Scenario]:
        """``scenarios``, remembered until their predictions are evaluated."""
        for scenario in scenarios:
            self._scenarios.append(scenario)
            yield scenario

    def add(self, part: Predictions) -> None:
        """Predictions of one batch; the last scenario read may still have targets to come."""
        self._parts.append(part)
        self._flush(len(self._scenarios) - 1)

    def finish(self) -> None:
        self._flush(len(self._scenarios))

    def _flush(self, complete: int) -> None:
        """Evaluate whole chunks of the first ``complete`` scenarios (all of them at the end)."""
        end = len(self._scenarios)
        while complete >= _CHUNK_SCENARIOS or (complete > 0 and complete == end):
            chunk = self._scenarios[:_CHUNK_SCENARIOS]
            del self._scenarios[: len(chunk)]
            complete -= len(chunk)
            end -= len(chunk)
            self.num_scenarios += len(chunk)
            self._evaluate(chunk)

    def _evaluate(self, chunk: list[Scenario]) -> None:
        if not self._parts:
            return
        predicted = Predictions.concatenate(self._parts)
        mine = np.isin(predicted.scenario_ids, [s.scenario_id for s in chunk])
        self._parts = [predicted.select(~mine)] if not mine.all() else []
        if not mine.any():
            return
        # Targets the feature pipeline skips (e.g. invalid at the current step) have no prediction.
        evaluation = evaluate_predictions(
            predicted.select(mine).challenge_modes(),
            chunk,
            allow_missing=True,
            chunk_size=_CHUNK_SCENARIOS,
        )
        self.accumulator.merge(evaluation.accumulator)
        self.num_targets += int(mine.sum())


@torch.no_grad()
def validate(
    model: torch.nn.Module,
    config: ExperimentConfig,
    ctx: DistContext,
    *,
    autocast: AbstractContextManager[Any],
) -> ValidationResult | None:
    """Validate ``model`` on ``config.train.val_data`` (``None`` when it is not set).

    Every rank must call this. The model is left in eval mode.
    """
    tc = config.train
    if not tc.val_data:
        return None
    model.eval()
    stream = _StreamingEvaluation()
    mine = stream.record(_scenarios(config, ctx.rank, ctx.world_size))
    loss_sum = 0.0
    loss_count = 0
    skipped: Counter[str] = Counter()
    for batch in iter_scenario_batches(mine, config.features, tc.val_batch_size, skipped=skipped):
        on_device = batch.to(ctx.device, non_blocking=True)
        with autocast:
            result = step(model, on_device, training=False)
        if result.loss is not None:
            count = int(result.loss.num_samples)
            if count:
                loss_sum += float(result.loss.total) * count
                loss_count += count
        stream.add(output_to_predictions(result.output, batch))
    stream.finish()
    totals = all_reduce_sum(
        torch.tensor(
            [loss_sum, float(loss_count), stream.num_scenarios, stream.num_targets],
            dtype=torch.float64,
        ),
        ctx,
    )
    if int(totals[3]) == 0:
        raise DataError(f"train.val_data {tc.val_data}: no targets to validate on")
    merged = all_gather_accumulator(stream.accumulator)
    summary = _summary_dict(merged.result().summary)
    loss = float(totals[0] / totals[1]) if float(totals[1]) > 0 else float("nan")
    return ValidationResult(summary, loss, int(totals[2]), int(totals[3]))
