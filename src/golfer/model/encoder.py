"""The hierarchical scene encoder: polyline feature extractors, then the ego interactions.

Legend: B batch, A agents, P polylines, S sets (A or P), n tokens per set (T history steps or V
points), D features.

1. Every agent history and every road polyline is a set of point tokens plus a context vector;
   stacked multi-head feature-extractor blocks (MnM, Mix = max-pool, Match = concat with the
   context) and a permutation-invariant pool give one latent per set.
2. The ego latent f_E (agent 0, the target) interacts with the road latents (``pl2a``) and the
   other agents' latents (``a2a``) through MnM blocks (Match = element-wise product with f_E,
   Mix = max-pool), giving f_R and f_A.
3. ``f_enc = MLP([f_E, f_R, f_A])``.
"""

from __future__ import annotations

import torch
from torch import nn

from golfer.data.tokens import AGENT_VX, AGENT_VY, AGENT_X, AGENT_Y, ROAD_X, ROAD_Y
from golfer.model.config import MatchKind, MixKind, ModelConfig
from golfer.model.layers import MLP, Norm, masked_max
from golfer.model.mnm import MnMContextBlock


def _context_block(
    config: ModelConfig, mix: MixKind, match: MatchKind, *, update_tokens: bool = True
) -> MnMContextBlock:
    return MnMContextBlock(
        config.hidden_dim,
        config.num_heads,
        mix=mix,
        match=match,
        norm=config.norm,
        activation=config.activation,
        mlp_ratio=config.mlp_ratio,
        update_tokens=update_tokens,
        match_normalized=config.match_normalized,
    )


class PolylineEncoder(nn.Module):
    """Feature extractor: one latent per set of point tokens (agent history or road polyline)."""

    def __init__(
        self,
        point_dim: int,
        context_dim: int,
        num_layers: int,
        config: ModelConfig,
        token_scale: torch.Tensor | None = None,
    ):
        super().__init__()
        d = config.hidden_dim
        # Divides each point feature before the first linear map (metres and m/s to order 1);
        # derived from the config, so not part of the state dict.
        scale = torch.ones(point_dim) if token_scale is None else token_scale
        self.token_scale: torch.Tensor
        self.register_buffer("token_scale", scale.to(torch.float32), persistent=False)
        self.token_embed = MLP(point_dim, d, d, config.activation)
        self.context_embed = MLP(context_dim, d, d, config.activation)
        self.blocks = nn.ModuleList(
            _context_block(config, config.mix, config.extractor_match) for _ in range(num_layers)
        )
        self.out_norm = Norm(2 * d, config.norm)
        self.out = nn.Linear(2 * d, d)

    def forward(
        self,
        tokens: torch.Tensor,
        token_mask: torch.Tensor,
        context: torch.Tensor,
        set_mask: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Encode B x S padded sets.

        Args:
            tokens: (B, S, n, Dp) point features.
            token_mask: (B, S, n) bool valid points.
            context: (B, S, Dc) context vector of each set.
            set_mask: (B, S) bool set slots in use.

        Returns:
            latent (B, S, D) and valid (B, S) bool (slot in use with at least one valid point).
        """
        b, s, n, _ = tokens.shape
        mask = (token_mask & set_mask.unsqueeze(-1)).reshape(b * s, n)
        valid = mask.any(dim=-1)
        # Padding may hold anything (even NaN): zero it before the first linear map.
        x = torch.where(mask.unsqueeze(-1), tokens.reshape(b * s, n, -1) / self.token_scale, 0.0)
        c = torch.where(valid.unsqueeze(-1), context.reshape(b * s, -1), 0.0)
        x = self.token_embed(x)
        c = self.context_embed(c)
        for block in self.blocks:
            x, c = block(x, c, mask, valid)
        pooled = torch.cat([masked_max(x, mask), c], dim=-1)
        latent = self.out(self.out_norm(pooled, valid))
        latent = torch.where(valid.unsqueeze(-1), latent, torch.zeros_like(latent))
        return latent.view(b, s, -1), valid.view(b, s)


class EgoInteraction(nn.Module):
    """Stacked MnM context blocks with the ego latent as the context: ``f = MnM(X, f_E, M)``."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.blocks = nn.ModuleList(
            _context_block(
                config,
                config.mix_of_interaction,
                config.interaction_match,
                # Only the context leaves the last block: its token MLP would be dead weight.
                update_tokens=i < config.interaction_layers - 1,
            )
            for i in range(config.interaction_layers)
        )

    def forward(self, ego: torch.Tensor, latents: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """ego (B, D), latents (B, S, D), mask (B, S) bool -> (B, D) (an empty set is fine)."""
        c_mask = torch.ones(ego.shape[0], dtype=torch.bool, device=ego.device)
        x, c = latents, ego
        for block in self.blocks:
            x, c = block(x, c, mask, c_mask)
        return c


class SceneEncoder(nn.Module):
    """Agents + road -> f_enc (B, D): feature extractors, pl2a and a2a interactions, fusion MLP."""

    def __init__(
        self,
        agent_point_dim: int,
        agent_context_dim: int,
        road_point_dim: int,
        road_context_dim: int,
        config: ModelConfig,
    ) -> None:
        super().__init__()
        d = config.hidden_dim
        agent_scale = torch.ones(agent_point_dim)
        agent_scale[[AGENT_X, AGENT_Y]] = config.position_scale_m
        agent_scale[[AGENT_VX, AGENT_VY]] = config.velocity_scale_mps
        road_scale = torch.ones(road_point_dim)
        road_scale[[ROAD_X, ROAD_Y]] = config.position_scale_m
        self.agent_encoder = PolylineEncoder(
            agent_point_dim, agent_context_dim, config.agent_layers, config, agent_scale
        )
        self.road_encoder = PolylineEncoder(
            road_point_dim, road_context_dim, config.road_layers, config, road_scale
        )
        self.pl2a = EgoInteraction(config)
        self.a2a = EgoInteraction(config)
        self.fuse_norm = nn.LayerNorm(3 * d)
        self.fuse = MLP(3 * d, config.mlp_ratio * d, d, config.activation)

    def forward(
        self,
        agent_latent: torch.Tensor,
        agent_valid: torch.Tensor,
        road_latent: torch.Tensor,
        road_valid: torch.Tensor,
    ) -> torch.Tensor:
        """Scene-level interaction of already extracted latents.

        Args:
            agent_latent: (B, A, D), agent 0 the target (ego).
            agent_valid: (B, A) bool.
            road_latent: (B, P, D).
            road_valid: (B, P) bool.

        Returns:
            f_enc (B, D).
        """
        f_e = agent_latent[:, 0]
        f_r = self.pl2a(f_e, road_latent, road_valid)
        f_a = self.a2a(f_e, agent_latent[:, 1:], agent_valid[:, 1:])
        fused = torch.cat([f_e, f_r, f_a], dim=-1)
        return self.fuse(self.fuse_norm(fused))
