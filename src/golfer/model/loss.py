"""The Golfer loss: NLL of the mixture component closest to the ground truth + mode cross-entropy.

Legend: B batch, K modes, T future steps. Pure functions of tensors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F

from golfer.data.batch import Batch
from golfer.errors import ShapeError
from golfer.model.config import AssignmentKind, LikelihoodKind
from golfer.model.decoder import ModelOutput
from golfer.model.goal import GoalConditioning

_LOG_2PI = math.log(2.0 * math.pi)
_LOG_4 = math.log(4.0)


@dataclass(frozen=True, eq=False)
class LossTerms:
    """Scalar loss terms (0-dim tensors) of one batch.

    Attributes:
        total: nll + ce, the quantity to minimise.
        nll: mean over samples of the per-step Gaussian NLL of the closest mode.
        ce: mean over samples of the cross-entropy of the logits toward the closest mode.
        num_samples: samples that contributed (those with at least one supervised step).
    """

    total: torch.Tensor
    nll: torch.Tensor
    ce: torch.Tensor
    num_samples: torch.Tensor


def gaussian_nll(
    means: torch.Tensor, scales: torch.Tensor, correlation: torch.Tensor, target: torch.Tensor
) -> torch.Tensor:
    """Negative log-likelihood of ``target`` under bivariate Gaussians.

    Args:
        means: (..., 2).
        scales: (..., 2) standard deviations, positive.
        correlation: (...) in (-1, 1).
        target: broadcastable to means.

    Returns:
        (...) ``log 2pi + log sx + log sy + log(1 - r^2)/2 + (zx^2 + zy^2 - 2 r zx zy) / (2 (1 - r^2))``.
    """
    z = (target - means) / scales
    zx, zy = z[..., 0], z[..., 1]
    one_minus_r2 = 1.0 - correlation.square()
    quad = (zx.square() + zy.square() - 2.0 * correlation * zx * zy) / (2.0 * one_minus_r2)
    log_det = scales.log().sum(dim=-1) + 0.5 * one_minus_r2.log()
    return _LOG_2PI + log_det + quad


def laplace_nll(means: torch.Tensor, scales: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Negative log-likelihood of ``target`` under independent Laplace distributions along x, y.

    Args:
        means: (..., 2).
        scales: (..., 2) Laplace scales b, positive.
        target: broadcastable to means.

    Returns:
        (...) ``log 4 + log bx + log by + |dx| / bx + |dy| / by``.
    """
    z = (target - means).abs() / scales
    return _LOG_4 + scales.log().sum(dim=-1) + z.sum(dim=-1)


def nll_floor(likelihood: LikelihoodKind, min_scale_m: float, max_correlation: float) -> float:
    """The smallest per-step NLL the decoder's bounds allow: an exact mean at the smallest scales
    (and, for the Gaussian, the largest correlation). The loss (NLL + CE, CE >= 0) never goes
    below it, so ``loss - nll_floor(...)`` is a non-negative size of the loss whatever the NLL's
    constants are (``bench/quality.py`` counts loss spikes on it)."""
    if likelihood == "laplace":
        return _LOG_4 + 2.0 * math.log(min_scale_m)
    return _LOG_2PI + 2.0 * math.log(min_scale_m) + 0.5 * math.log(1.0 - max_correlation**2)


def step_nll(output: ModelOutput, target: torch.Tensor, likelihood: LikelihoodKind) -> torch.Tensor:
    """(B, K, T) per-step NLL of ``target`` (B, T, 2) under every mode of ``output`` (float32)."""
    means, scales = output.means.float(), output.scales.float()
    target = target.float().unsqueeze(1)
    if likelihood == "laplace":
        return laplace_nll(means, scales, target)
    return gaussian_nll(means, scales, output.correlation.float(), target)


def closest_mode(
    means: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, by: AssignmentKind = "ade"
) -> torch.Tensor:
    """Index of the mode closest to ``target``: by the mean Euclidean distance over the valid
    steps (``by="ade"``) or by the distance at the last valid step (``"fde"``).

    Args:
        means: (B, K, T, 2).
        target: (B, T, 2).
        mask: (B, T) bool steps that count (invalid steps never influence the choice).

    Returns:
        (B,) int64 (0 for a sample without valid steps).
    """
    if by == "fde":
        t = mask.shape[1]
        last = t - 1 - mask.flip(1).to(torch.int8).argmax(dim=1)  # (B,)
        mask = mask & (torch.arange(t, device=mask.device) == last.unsqueeze(1))
    dist = (means - target.unsqueeze(1)).norm(dim=-1)  # (B, K, T)
    dist = torch.where(mask.unsqueeze(1), dist, torch.zeros_like(dist))
    return dist.sum(dim=-1).argmin(dim=-1)


def golfer_loss(
    output: ModelOutput,
    batch: Batch,
    goal: GoalConditioning | None = None,
    likelihood: LikelihoodKind = "gaussian",
    assignment: AssignmentKind = "ade",
) -> LossTerms:
    """Loss of ``output`` against the batch's target futures.

    Supervised steps are the valid future steps minus the visible goal states. Per sample, the NLL
    is the mean over supervised steps of the closest mode's NLL (Gaussian or Laplace, as the
    model's ``likelihood``; closest by the model's ``mode_assignment``, :func:`closest_mode`);
    the cross-entropy pushes the logits toward that mode. Both are averaged over the samples with
    at least one supervised step; a batch with none gives zeros (still connected to the graph,
    with zero gradients). The NLL can be negative (small scales on a good fit).
    """
    # float32 whatever autocast did upstream: squared normalised errors overflow half precision.
    means, scales, correlation = (
        output.means.float(),
        output.scales.float(),
        output.correlation.float(),
    )
    target = batch.target_future_xy.float()
    mask = batch.target_future_mask
    b, _, t, _ = means.shape
    if tuple(mask.shape) != (b, t):
        raise ShapeError(
            f"loss: batch future mask has shape {tuple(mask.shape)}, the output needs {(b, t)}"
        )
    if goal is not None:
        mask = mask & ~goal.visible_mask
    target = torch.where(mask.unsqueeze(-1), target, torch.zeros_like(target))
    best = closest_mode(means, target, mask, assignment)  # (B,)
    index = best.view(-1, 1, 1, 1).expand(-1, 1, t, 2)
    best_output = ModelOutput(
        means=means.gather(1, index),
        scales=scales.gather(1, index),
        correlation=correlation.gather(1, best.view(-1, 1, 1).expand(-1, 1, t)),
        logits=output.logits[:, :1],
    )
    nll_bt = step_nll(best_output, target, likelihood).squeeze(1)  # (B, T)
    nll_bt = torch.where(mask, nll_bt, torch.zeros_like(nll_bt))
    count = mask.sum(dim=1)
    has = count > 0
    sample_nll = nll_bt.sum(dim=1) / count.clamp(min=1).to(nll_bt.dtype)
    sample_ce = F.cross_entropy(output.logits.float(), best, reduction="none")
    n = has.sum().to(nll_bt.dtype)
    denom = n.clamp(min=1.0)
    # A sample without supervised steps already has a zero NLL; only its CE needs dropping.
    nll = sample_nll.sum() / denom
    ce = torch.where(has, sample_ce, torch.zeros_like(sample_ce)).sum() / denom
    return LossTerms(total=nll + ce, nll=nll, ce=ce, num_samples=n.detach())
