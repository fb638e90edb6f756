"""GolferModel: the typed batch in, Gaussian-mixture trajectories out.

Legend: B batch, A agents, P polylines, T history steps, V points, K modes, D features.
The model knows nothing of files, trainers or plots.
"""

from __future__ import annotations

import torch
from torch import nn

from golfer.data.batch import (
    AGENT_CONTEXT_DIM,
    AGENT_POINT_DIM,
    ROAD_CONTEXT_DIM,
    ROAD_POINT_DIM,
    Batch,
)
from golfer.model.config import ModelConfig
from golfer.model.decoder import GMMDecoder, ModelOutput
from golfer.model.encoder import SceneEncoder
from golfer.model.goal import GoalConditioning, GoalTokens, build_goal_tokens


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
        return self.forward_tensors(
            batch.agent_tokens,
            batch.agent_token_mask,
            batch.agent_context,
            batch.agent_mask,
            batch.road_tokens,
            batch.road_token_mask,
            batch.road_context,
            batch.road_mask,
            goal_tokens=None
            if goal is None
            else build_goal_tokens(batch, goal, self.config.goal_max_visible),
        )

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
        goal_tokens: GoalTokens | None = None,
    ) -> ModelOutput:
        """The forward pass on the batch's tensors (shapes as in :class:`~golfer.data.batch.Batch`).

        ``goal_tokens`` (from :func:`~golfer.model.goal.build_goal_tokens`) are encoded by the same
        feature extractors and join the agent and road sets as one more slot each.
        """
        enc = self.encoder
        agent_latent, agent_valid = enc.agent_encoder(
            agent_tokens, agent_token_mask, agent_context, agent_mask
        )
        road_latent, road_valid = enc.road_encoder(
            road_tokens, road_token_mask, road_context, road_mask
        )
        if goal_tokens is not None:
            tokens = goal_tokens
            goal_agent, goal_agent_valid = enc.agent_encoder(
                tokens.agent_tokens,
                tokens.agent_token_mask,
                tokens.agent_context,
                tokens.agent_mask,
            )
            goal_road, goal_road_valid = enc.road_encoder(
                tokens.road_tokens, tokens.road_token_mask, tokens.road_context, tokens.road_mask
            )
            agent_latent = torch.cat([agent_latent, goal_agent], dim=1)
            agent_valid = torch.cat([agent_valid, goal_agent_valid], dim=1)
            road_latent = torch.cat([road_latent, goal_road], dim=1)
            road_valid = torch.cat([road_valid, goal_road_valid], dim=1)
        f_enc = enc(agent_latent, agent_valid, road_latent, road_valid)
        return self.decoder(f_enc)


def count_parameters(model: nn.Module, *, trainable_only: bool = True) -> int:
    """Number of (trainable) parameters of ``model``."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad or not trainable_only)


def parameter_breakdown(model: nn.Module) -> dict[str, int]:
    """Parameters per top-level child module (and ``"total"``)."""
    counts = {name: count_parameters(child) for name, child in model.named_children()}
    if isinstance(model, GolferModel):
        counts = {
            name: count_parameters(child) for name, child in model.encoder.named_children()
        } | {"decoder": count_parameters(model.decoder)}
    counts["total"] = count_parameters(model)
    return counts
