"""Masked building blocks: pooling, normalisation, activations and MLPs over padded token sets.

Legend: N sets (any leading dims flattened), n tokens per set, D features. Every function takes the
valid mask next to its tokens; padding never reaches a valid output.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from golfer.model.config import ActivationKind, NormKind


def make_activation(kind: ActivationKind) -> nn.Module:
    """The activation module named ``kind``."""
    if kind == "relu":
        return nn.ReLU()
    if kind == "gelu":
        return nn.GELU()
    if kind == "silu":
        return nn.SiLU()
    raise ValueError(f"unknown activation {kind!r}")


def masked_max(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Max over the token axis of the valid tokens; a set without valid tokens pools to zeros.

    Args:
        x: (..., n, D).
        mask: (..., n) bool.

    Returns:
        (..., D).
    """
    if x.shape[-2] == 0:  # e.g. a scene whose only agent is the target
        return x.new_zeros(x.shape[:-2] + x.shape[-1:])
    filled = x.masked_fill(~mask.unsqueeze(-1), float("-inf"))
    pooled = filled.amax(dim=-2)
    return torch.where(mask.any(dim=-1, keepdim=True), pooled, torch.zeros_like(pooled))


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean over the token axis of the valid tokens; a set without valid tokens pools to zeros.

    Args:
        x: (..., n, D).
        mask: (..., n) bool.

    Returns:
        (..., D).
    """
    # where(), not a multiply: padding may hold inf or NaN and 0 * inf is NaN.
    zeroed = torch.where(mask.unsqueeze(-1), x, torch.zeros_like(x))
    count = mask.sum(dim=-1, keepdim=True).clamp(min=1).to(x.dtype)
    return zeroed.sum(dim=-2) / count


class _AllReduceSum(torch.autograd.Function):
    """Sum over processes whose gradient is the sum of the processes' gradients.

    Every rank's loss depends on every rank's contribution to the sum, so d(total loss)/d(input)
    is the all-reduced incoming gradient.
    """

    @staticmethod
    def forward(ctx: Any, t: torch.Tensor) -> torch.Tensor:
        import torch.distributed as dist

        out = t.clone()
        dist.all_reduce(out)
        return out

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> torch.Tensor:
        import torch.distributed as dist

        out = grad.contiguous().clone()
        dist.all_reduce(out)
        return out


def _all_reduce_sum(t: torch.Tensor) -> torch.Tensor:
    """Sum of ``t`` over the processes of the default group (``t`` itself outside DDP)."""
    import torch.distributed as dist

    if not (dist.is_available() and dist.is_initialized()) or dist.get_world_size() == 1:
        return t
    result = _AllReduceSum.apply(t)
    assert isinstance(result, torch.Tensor)
    return result


class MaskedBatchNorm(nn.Module):
    """BatchNorm over the feature axis whose statistics count valid tokens only.

    In training the batch statistics are the mean and (biased) variance over every valid token of
    every set, on every process of a DDP run (the statistics are synchronised, like
    :class:`torch.nn.SyncBatchNorm`, so a global batch split over N ranks normalises exactly as
    on one process); running statistics are updated like :class:`torch.nn.BatchNorm1d`. A batch
    without valid tokens normalises with the running statistics and leaves them unchanged.
    """

    running_mean: torch.Tensor
    running_var: torch.Tensor

    def __init__(self, dim: int, *, momentum: float = 0.1, eps: float = 1e-5) -> None:
        super().__init__()
        self.momentum = momentum
        self.eps = eps
        self.weight = nn.Parameter(torch.ones(dim))
        self.bias = nn.Parameter(torch.zeros(dim))
        self.register_buffer("running_mean", torch.zeros(dim))
        self.register_buffer("running_var", torch.ones(dim))

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Normalise x (..., D) whose valid entries are mask (...) bool."""
        if self.training:
            m = mask.unsqueeze(-1)
            d = x.shape[-1]
            zeroed = torch.where(m, x, torch.zeros_like(x)).reshape(-1, d)
            # Two passes (sum, then centred squares) keep the variance free of cancellation.
            first = _all_reduce_sum(
                torch.cat([zeroed.sum(dim=0), mask.sum().to(x.dtype).reshape(1)])
            )
            count = first[d]
            n = count.clamp(min=1)
            mean = first[:d] / n
            centred = torch.where(m, x - mean, torch.zeros_like(x)).reshape(-1, d)
            var = _all_reduce_sum(centred.square().sum(dim=0)) / n
            has_valid = count > 0
            mean = torch.where(has_valid, mean, self.running_mean)
            var = torch.where(has_valid, var, self.running_var)
            with torch.no_grad():
                unbiased = var * n / (n - 1).clamp(min=1)
                new_mean = (1 - self.momentum) * self.running_mean + self.momentum * mean
                new_var = (1 - self.momentum) * self.running_var + self.momentum * unbiased
                self.running_mean.copy_(torch.where(has_valid, new_mean, self.running_mean))
                self.running_var.copy_(torch.where(has_valid, new_var, self.running_var))
        else:
            mean, var = self.running_mean, self.running_var
        return (x - mean) * torch.rsqrt(var + self.eps) * self.weight + self.bias


class Norm(nn.Module):
    """LayerNorm or valid-token BatchNorm behind one ``forward(x, mask)`` signature."""

    def __init__(self, dim: int, kind: NormKind) -> None:
        super().__init__()
        self.kind = kind
        self.layer = nn.LayerNorm(dim) if kind == "layer" else None
        self.batch = MaskedBatchNorm(dim) if kind == "batch" else None

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """x (..., D), mask (...) bool -> (..., D)."""
        if self.layer is not None:
            return self.layer(x)
        assert self.batch is not None
        return self.batch(x, mask)


class MLP(nn.Module):
    """``Linear -> act -> Linear`` (the feed-forward part of every block)."""

    def __init__(
        self, in_dim: int, hidden_dim: int, out_dim: int, activation: ActivationKind
    ) -> None:
        super().__init__()
        self.fc1 = nn.Linear(in_dim, hidden_dim)
        self.act = make_activation(activation)
        self.fc2 = nn.Linear(hidden_dim, out_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(self.act(self.fc1(x)))
