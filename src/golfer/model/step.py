"""The one step shared by training, validation and testing: batch in, loss terms and output out."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from golfer.data.batch import Batch
from golfer.model.decoder import ModelOutput
from golfer.model.goal import sample_goal_conditioning
from golfer.model.golfer import GolferModel
from golfer.model.loss import LossTerms, golfer_loss


@dataclass(frozen=True, eq=False)
class StepResult:
    """What one forward pass gives.

    Attributes:
        loss: NLL + CE terms (``None`` when asked not to compute them, e.g. on the testing split,
            which has no future).
        output: the model output (agent frame; means (B, K, T, 2), logits (B, K), ...).
    """

    loss: LossTerms | None
    output: ModelOutput


def unwrap(model: torch.nn.Module) -> GolferModel:
    """The GolferModel inside a DDP (or compiled) wrapper."""
    inner = getattr(model, "module", model)
    inner = getattr(inner, "_orig_mod", inner)
    if not isinstance(inner, GolferModel):
        raise TypeError(f"expected a GolferModel, got {type(inner).__name__}")
    return inner


def step(
    model: torch.nn.Module,
    batch: Batch,
    *,
    training: bool,
    generator: torch.Generator | None = None,
    with_loss: bool = True,
) -> StepResult:
    """Forward ``batch`` (already on the model's device) and compute the loss.

    In training the target's future is fed as a masked goal (drawn with ``generator``, when the
    model config enables it); otherwise the goal is fully masked, as at inference. The caller
    chooses train/eval mode, autocast and no_grad; this function only computes.
    """
    config = unwrap(model).config
    goal = None
    if training:
        goal = sample_goal_conditioning(batch, config, generator)
    output = model(batch, goal)
    loss = (
        golfer_loss(output, batch, goal, config.likelihood, config.mode_assignment)
        if with_loss
        else None
    )
    return StepResult(loss=loss, output=output)
