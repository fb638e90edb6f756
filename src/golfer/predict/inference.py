"""Batched inference: model outputs (agent frame) to world-frame :class:`~golfer.predictions.Predictions`."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import torch

from golfer.data import Batch
from golfer.errors import CheckpointError, DataError
from golfer.geometry import agent_to_world
from golfer.model import ModelOutput
from golfer.predictions import Predictions


def output_to_predictions(output: ModelOutput, batch: Batch) -> Predictions:
    """World-frame trajectories (Gaussian means) and softmax scores of one batch.

    Shapes: means (B, K, T, 2) in each target's agent frame; origin (B, 2) and heading (B,)
    place the frame in the world.
    """
    means = output.means.detach().float().cpu().numpy().astype(np.float64)
    origin = batch.origin_xy.detach().cpu().numpy().astype(np.float64)
    heading = batch.heading.detach().cpu().numpy().astype(np.float64)
    xy_world = agent_to_world(means, origin, heading)
    scores = torch.softmax(output.logits.detach().float(), dim=-1).cpu().numpy()
    return Predictions(
        scenario_ids=np.asarray(batch.scenario_ids, dtype=str),
        track_ids=batch.track_ids.detach().cpu().numpy().astype(np.int64),
        object_types=batch.object_types.detach().cpu().numpy().astype(np.int8),
        trajectories_xy=xy_world.astype(np.float32),
        scores=scores.astype(np.float32),
    )


class NoSamplesError(DataError):
    """The batches held no target at all (nothing was predicted)."""


def _check_finite(output: ModelOutput, batch: Batch) -> None:
    # A model's non-finite output is its failure: it must never pass as (or be replaced by) a
    # prediction without the user knowing.
    finite = torch.isfinite(output.means.detach()).flatten(1).all(1) & torch.isfinite(
        output.logits.detach()
    ).flatten(1).all(1)
    if not bool(finite.all()):
        i = int(torch.nonzero(~finite)[0])
        raise CheckpointError(
            f"the model gives non-finite outputs for {int((~finite).sum())} of {finite.numel()} "
            f"targets of a batch (first: scenario {batch.scenario_ids[i]} track "
            f"{int(batch.track_ids[i])}); its weights or inputs are broken"
        )


@torch.no_grad()
def predict_batches(
    model: torch.nn.Module, batches: Iterable[Batch], device: str | torch.device = "cpu"
) -> Predictions:
    """Predictions of every target of ``batches`` with the goal fully masked (inference mode).

    The model is put in eval mode on ``device``. Raises :class:`NoSamplesError` when
    ``batches`` is empty, :class:`~golfer.errors.CheckpointError` when an output is not finite.
    Errors of reading the batches (a corrupt record) pass through unchanged.
    """
    # Imported here: golfer.train imports this module (validation predicts with it).
    from golfer.model.step import step

    dev = torch.device(device)
    model.to(dev).eval()
    parts = []
    for batch in batches:
        result = step(model, batch.to(dev), training=False, with_loss=False)
        _check_finite(result.output, batch)
        parts.append(output_to_predictions(result.output, batch))
    if not parts:
        raise NoSamplesError("predict: no samples to predict (no targets in the data)")
    return Predictions.concatenate(parts)
