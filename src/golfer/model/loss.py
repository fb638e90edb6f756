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
from golfer.model.decoder import ModelOutput
from golfer.model.goal import GoalConditioning

_LOG_2PI = math.log(2.0 * math.pi)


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


def closest_mode(means: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Index of the mode with the smallest mean Euclidean distance to ``target`` over valid steps.

    Args:
        means: (B, K, T, 2).
        target: (B, T, 2).
        mask: (B, T) bool steps that count (invalid steps never influence the choice).

    Returns:
        (B,) int64 (0 for a sample without valid steps).
    """
    dist = (means - target.unsqueeze(1)).norm(dim=-1)  # (B, K, T)
    dist = torch.where(mask.unsqueeze(1), dist, torch.zeros_like(dist))
    return dist.sum(dim=-1).argmin(dim=-1)


def golfer_loss(
    output: ModelOutput, batch: Batch, goal: GoalConditioning | None = None
) -> LossTerms:
    """Loss of ``output`` against the batch's target futures.

    Supervised steps are the valid future steps minus the visible goal states. Per sample, the NLL
    is the mean over supervised steps of the closest mode's Gaussian NLL; the cross-entropy pushes
    the logits toward that mode. Both are averaged over the samples with at least one supervised
    step; a batch with none gives zeros (still connected to the graph, with zero gradients). The NLL
    can be negative (small scales on a good fit).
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
    best = closest_mode(means, target, mask)  # (B,)
    index = best.view(-1, 1, 1, 1).expand(-1, 1, t, 2)
    best_means = means.gather(1, index).squeeze(1)
    best_scales = scales.gather(1, index).squeeze(1)
    best_corr = correlation.gather(1, best.view(-1, 1, 1).expand(-1, 1, t)).squeeze(1)
    step_nll = gaussian_nll(best_means, best_scales, best_corr, target)  # (B, T)
    step_nll = torch.where(mask, step_nll, torch.zeros_like(step_nll))
    count = mask.sum(dim=1)
    has = count > 0
    sample_nll = step_nll.sum(dim=1) / count.clamp(min=1).to(step_nll.dtype)
    sample_ce = F.cross_entropy(output.logits.float(), best, reduction="none")
    n = has.sum().to(step_nll.dtype)
    denom = n.clamp(min=1.0)
    # A sample without supervised steps already has a zero NLL; only its CE needs dropping.
    nll = sample_nll.sum() / denom
    ce = torch.where(has, sample_ce, torch.zeros_like(sample_ce)).sum() / denom
    return LossTerms(total=nll + ce, nll=nll, ce=ce, num_samples=n.detach())
