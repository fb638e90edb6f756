"""Periodic validation: loss and the WOMD leaderboard summary on scenarios, shared out over ranks.

Each rank predicts every W-th validation scenario with the shared :func:`~golfer.model.step.step`;
rank 0 gathers the predictions and computes the metrics once on all of them, so the result does
not depend on the number of ranks (mAP pools every prediction of a bucket before computing AP).
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Iterator
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any

import torch

from golfer.data import iter_scenario_batches
from golfer.errors import DataError
from golfer.experiment.config import ExperimentConfig
from golfer.metrics import LEADERBOARD_KEYS, LeaderboardSummary, evaluate_predictions
from golfer.model.step import step
from golfer.predict.inference import output_to_predictions
from golfer.predictions import Predictions
from golfer.scenario import Scenario
from golfer.train.distributed import (
    DistContext,
    all_reduce_sum,
    broadcast_from_main,
    gather_to_main,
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
    mine = _scenarios(config, ctx.rank, ctx.world_size)
    parts: list[Predictions] = []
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
        parts.append(output_to_predictions(result.output, batch))
    totals = all_reduce_sum(torch.tensor([loss_sum, float(loss_count)], dtype=torch.float64), ctx)
    gathered = gather_to_main(parts, ctx)
    payload: tuple[dict[str, float], int, int] | None = None
    if gathered is not None:
        all_parts = [p for rank_parts in gathered for p in rank_parts]
        if not all_parts:
            raise DataError(f"train.val_data {tc.val_data}: no targets to validate on")
        predictions = Predictions.concatenate(all_parts).challenge_modes()
        # Streamed a second time rather than kept: a validation set need not fit in memory.
        # Targets the feature pipeline skips (e.g. invalid at the current step) have no prediction.
        evaluation = evaluate_predictions(predictions, _scenarios(config), allow_missing=True)
        payload = (
            _summary_dict(evaluation.summary),
            int(evaluation.num_scenarios),
            predictions.num_targets,
        )
    payload = broadcast_from_main(payload, ctx)
    assert payload is not None
    summary, num_scenarios, num_targets = payload
    loss = float(totals[0] / totals[1]) if float(totals[1]) > 0 else float("nan")
    return ValidationResult(summary, loss, num_scenarios, num_targets)
