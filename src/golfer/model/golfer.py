"""GolferModel: the typed batch in, Gaussian-mixture trajectories out.

Legend: B batch, A agents, P polylines, T history steps, V points, K modes, D features.
The model knows nothing of files, trainers or plots.
"""

from __future__ import annotations

import dataclasses

import torch
from torch import nn

from golfer.constants import STEP_S
from golfer.data.batch import Batch, SetTensors
from golfer.data.tokens import (
    AGENT_CONTEXT_DIM,
    AGENT_POINT_DIM,
    AGENT_VELOCITY,
    ROAD_CONTEXT_DIM,
    ROAD_POINT_DIM,
)
from golfer.model.config import ModelConfig
from golfer.model.decoder import GMMDecoder, ModelOutput
from golfer.model.encoder import SceneEncoder
from golfer.model.goal import GoalConditioning, GoalTokens, build_goal_tokens

INPUT_NAMES = (
    "agent_tokens",
    "agent_token_mask",
    "agent_context",
    "agent_mask",
    "road_tokens",
    "road_token_mask",
    "road_context",
    "road_mask",
)
"""The Batch fields the network reads, in the order of :meth:`GolferModel.forward_tensors`."""


def batch_inputs(batch: Batch) -> tuple[torch.Tensor, ...]:
    """The positional inputs of :meth:`GolferModel.forward_tensors` taken from ``batch``."""
    return tuple(getattr(batch, name) for name in INPUT_NAMES)


class GolferModel(nn.Module):
    """MnM encoder (feature extractors, pl2a, a2a) + K-branch GMM decoder.

    ``forward(batch)`` is inference (future fully masked); in training pass the conditioning from
    :func:`~golfer.model.goal.sample_goal_conditioning`, whose visible states join the agent or the
    road set as extra tokens.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.config = config
        self.encoder = SceneEncoder(
            AGENT_POINT_DIM, AGENT_CONTEXT_DIM, ROAD_POINT_DIM, ROAD_CONTEXT_DIM, config
        )
        self.decoder = GMMDecoder(config)

    def forward(self, batch: Batch, goal: GoalConditioning | None = None) -> ModelOutput:
        """Predict K trajectories per sample in the target's agent frame.

        Args:
            batch: B samples (agent 0 the target).
            goal: visible future states (training); None = fully masked (inference).
        """
        goal_tokens = (
            None if goal is None else build_goal_tokens(batch, goal, self.config.goal_max_visible)
        )
        return self.forward_tensors(*batch_inputs(batch), goal_tokens=goal_tokens)

    def forward_tensors(
        self,
        agent_tokens: torch.Tensor,
        agent_token_mask: torch.Tensor,
        agent_context: torch.Tensor,
        agent_mask: torch.Tensor,
        road_tokens: torch.Tensor,
        road_token_mask: torch.Tensor,
        road_context: torch.Tensor,
        road_mask: torch.Tensor,
        *,
        goal_tokens: GoalTokens | None = None,
    ) -> ModelOutput:
        """The forward pass on the :data:`INPUT_NAMES` tensors, shaped as in :class:`Batch`.

        ``goal_tokens`` (from :func:`~golfer.model.goal.build_goal_tokens`) are encoded by the same
        feature extractors and join the agent and road sets as one more slot each.
        """
        enc = self.encoder
        agents: SetTensors = (agent_tokens, agent_token_mask, agent_context, agent_mask)
        roads: SetTensors = (road_tokens, road_token_mask, road_context, road_mask)
        if goal_tokens is not None:
            # One extractor call over scene and goal sets: BatchNorm sees all valid tokens at once.
            agents = _append_set(agents, goal_tokens.agent_set)
            roads = _append_set(roads, goal_tokens.road_set)
        agent_latent, agent_valid = enc.agent_encoder(*agents)
        road_latent, road_valid = enc.road_encoder(*roads)
        f_enc = enc(agent_latent, agent_valid, road_latent, road_valid)
        output = self.decoder(f_enc)
        if self.config.trajectory_anchor == "constant_velocity":
            anchor = constant_velocity_anchor(
                agent_tokens,
                agent_token_mask,
                output.means.shape[2],
                velocity_steps=self.config.anchor_velocity_steps,
            )
            output = dataclasses.replace(output, means=output.means + anchor.unsqueeze(1))
        return output


def constant_velocity_anchor(
    agent_tokens: torch.Tensor,
    agent_token_mask: torch.Tensor,
    num_steps: int,
    *,
    velocity_steps: int = 1,
) -> torch.Tensor:
    """(B, T, 2) the target's constant-velocity extrapolation, agent frame.

    The target (agent 0) at its current state (the last history token) moves on at its current
    velocity, or at the mean of its velocities over the last ``velocity_steps`` history steps
    (the valid ones: measurement noise averages out); zero where the current state is invalid
    (padding). With
    ``trajectory_anchor="constant_velocity"`` the decoder's means are offsets from it, so a
    fresh network already predicts the baseline and training learns the departures from it.
    """
    recent = agent_tokens[:, 0, -velocity_steps:, AGENT_VELOCITY]  # (B, N, 2)
    valid = agent_token_mask[:, 0, -velocity_steps:, None].to(recent.dtype)
    velocity = (recent * valid).sum(dim=1) / valid.sum(dim=1).clamp(min=1.0)
    velocity = velocity * agent_token_mask[:, 0, -1, None]
    time_s = torch.arange(1, num_steps + 1, dtype=velocity.dtype, device=velocity.device) * STEP_S
    return velocity.unsqueeze(1) * time_s.view(1, -1, 1)


def _append_set(scene: SetTensors, extra: SetTensors) -> SetTensors:
    """Concatenate two groups of sets (tokens, token mask, context, set mask) along S.

    The group with fewer tokens per set is padded with masked tokens.
    """
    n = max(scene[0].shape[2], extra[0].shape[2])

    def pad(tokens: torch.Tensor, mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        missing = n - tokens.shape[2]
        if missing == 0:
            return tokens, mask
        return (
            torch.nn.functional.pad(tokens, (0, 0, 0, missing)),
            torch.nn.functional.pad(mask, (0, missing), value=False),
        )

    scene_tokens, scene_mask = pad(scene[0], scene[1])
    extra_tokens, extra_mask = pad(extra[0], extra[1])
    return (
        torch.cat([scene_tokens, extra_tokens], dim=1),
        torch.cat([scene_mask, extra_mask], dim=1),
        torch.cat([scene[2], extra[2]], dim=1),
        torch.cat([scene[3], extra[3]], dim=1),
    )


def count_parameters(model: nn.Module, *, trainable_only: bool = True) -> int:
    """Number of (trainable) parameters of ``model``."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad or not trainable_only)


def parameter_breakdown(model: nn.Module) -> dict[str, int]:
    """Parameters per child module (of a GolferModel: per encoder part and the decoder) and total."""
    if isinstance(model, GolferModel):
        children = [*model.encoder.named_children(), ("decoder", model.decoder)]
    else:
        children = list(model.named_children())
    counts = {name: count_parameters(child) for name, child in children}
    counts["total"] = count_parameters(model)
    return counts
