"""The GMM decoder: K independent MLP branches, each one trajectory of 2-D Gaussians and a logit.

Legend: B batch, K modes, T future steps, D features.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from golfer.errors import ShapeError
from golfer.model.config import ActivationKind, ModelConfig
from golfer.model.layers import make_activation


@dataclass(frozen=True, eq=False)
class ModelOutput:
    """Per-target Gaussian-mixture trajectories, in the target's agent frame.

    Attributes:
        means: (B, K, T, 2) float mean positions, m.
        scales: (B, K, T, 2) float scales along x and y, m (bounded, positive): standard
            deviations of Gaussians, or Laplace scales b (``ModelConfig.likelihood``).
        correlation: (B, K, T) float correlation of x and y, in (-1, 1) (0 for Laplace).
        logits: (B, K) float mode logits (softmax gives the mode probabilities).
    """

    means: torch.Tensor
    scales: torch.Tensor
    correlation: torch.Tensor
    logits: torch.Tensor

    def __post_init__(self) -> None:
        b, k, t, _ = self.means.shape
        expect = {
            "means": (b, k, t, 2),
            "scales": (b, k, t, 2),
            "correlation": (b, k, t),
            "logits": (b, k),
        }
        for name, shape in expect.items():
            actual = tuple(getattr(self, name).shape)
            if actual != shape:
                raise ShapeError(f"output.{name}: expected shape {shape}, got {actual}")

    @property
    def probabilities(self) -> torch.Tensor:
        """(B, K) mode probabilities."""
        return self.logits.softmax(dim=-1)


class ModeBranches(nn.Module):
    """K independent MLPs ``in -> hidden -> hidden -> out`` evaluated in one batched matmul."""

    def __init__(
        self,
        num_branches: int,
        in_dim: int,
        hidden_dim: int,
        out_dim: int,
        activation: ActivationKind,
    ) -> None:
        super().__init__()
        dims = (in_dim, hidden_dim, hidden_dim, out_dim)
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in itertools.pairwise(dims):
            bound = 1.0 / math.sqrt(fan_in)
            self.weights.append(
                nn.Parameter(torch.empty(num_branches, fan_in, fan_out).uniform_(-bound, bound))
            )
            self.biases.append(
                nn.Parameter(torch.empty(num_branches, fan_out).uniform_(-bound, bound))
            )
        self.act = make_activation(activation)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, in) -> (B, K, out)."""
        y = torch.einsum("bi,kio->bko", x, self.weights[0]) + self.biases[0]
        for i in range(1, len(self.weights)):
            y = torch.einsum("bki,kio->bko", self.act(y), self.weights[i]) + self.biases[i]
        return y


class GMMDecoder(nn.Module):
    """f_enc (B, D) -> :class:`ModelOutput` with bounded scales and correlations.

    Means are the running sum of ``step_unit_m * raw`` displacements, scales (m)
    ``min_scale_m + softplus(raw)`` clamped at ``max_scale_m``, the correlation
    ``max_correlation * tanh(raw)`` (0 for the Laplace likelihood): the NLL stays finite for
    any input.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.num_steps = config.num_future_steps
        self.step_unit = config.step_unit_m
        self.min_scale = config.min_scale_m
        self.max_scale = config.max_scale_m
        self.max_correlation = config.max_correlation
        self.laplace = config.likelihood == "laplace"
        self.branches = ModeBranches(
            config.num_modes,
            config.hidden_dim,
            config.decoder_hidden_dim,
            5 * config.num_future_steps + 1,
            config.activation,
        )
        if config.initial_scale_m is not None:
            # Start the standard deviations at about initial_scale_m: a fresh network's errors
            # are metres, and an NLL under small scales begins in the hundreds.
            raw = config.initial_scale_m - config.min_scale_m
            inverse_softplus = raw + math.log(-math.expm1(-raw))
            t = config.num_future_steps
            with torch.no_grad():
                bias = self.branches.biases[-1]
                scale_columns = torch.arange(t) * 5
                bias[:, scale_columns + 2] = inverse_softplus
                bias[:, scale_columns + 3] = inverse_softplus

    def forward(self, f_enc: torch.Tensor) -> ModelOutput:
        y = self.branches(f_enc)
        b, k, _ = y.shape
        t = self.num_steps
        steps = y[..., : 5 * t].reshape(b, k, t, 5)
        scales = self.min_scale + F.softplus(steps[..., 2:4])
        correlation = self.max_correlation * torch.tanh(steps[..., 4])
        if self.laplace:
            correlation = torch.zeros_like(correlation)
        return ModelOutput(
            means=self.step_unit * steps[..., 0:2].cumsum(dim=2),
            scales=scales.clamp(max=self.max_scale),
            correlation=correlation,
            logits=y[..., 5 * t],
        )
