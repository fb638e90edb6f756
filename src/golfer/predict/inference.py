"""Batched inference: model outputs (agent frame) to world-frame :class:`~golfer.predictions.Predictions`."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import torch

from golfer.data import Batch
from golfer.errors import DataError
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
        scenario_ids=np.asarray(batch.scenario_id, dtype=str),
        track_ids=batch.track_id.detach().cpu().numpy().astype(np.int64),
        object_types=batch.object_type.detach().cpu().numpy().astype(np.int8),
        trajectories_xy=xy_world.astype(np.float32),
        scores=scores.astype(np.float32),
    )


@torch.no_grad()
def predict_batches(
    model: torch.nn.Module, batches: Iterable[Batch], device: str | torch.device = "cpu"
) -> Predictions:
    """Predictions of every target of ``batches`` with the goal fully masked (inference mode).

    The model is put in eval mode on ``device``. Raises :class:`~golfer.errors.DataError` when
    ``batches`` is empty.
    """
    # Imported here: golfer.train imports this module (validation predicts with it).
    from golfer.model.step import step

    dev = torch.device(device)
    model.to(dev).eval()
    parts = []
    for batch in batches:
        result = step(model, batch.to(dev), training=False, with_loss=False)
        parts.append(output_to_predictions(result.output, batch))
    if not parts:
        raise DataError("predict: no samples to predict (no targets in the data)")
    return Predictions.concatenate(parts)
