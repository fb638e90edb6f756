"""Masked goal conditioning: which future states of the target the model may see, and their tokens.

Legend: B batch, T future steps, G goal tokens (the cap on visible states), D features.

In training the target's future is masked at ``goal_mask_ratio`` (per state or per sample, the
config's ``goal_mask_unit``) with at most ``goal_max_visible`` states left visible; a coin toss per sample decides whether they join the agent set (as an agent
whose tokens have ``AGENT_TIME > 0``) or the road set (as a polyline with ``ROAD_CTX_IS_GOAL = 1``).
Visible states are left out of the loss. Inference is the fully masked case (``goal=None``).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from golfer.constants import STEP_S
from golfer.data.batch import Batch, SceneSets
from golfer.data.tokens import (
    AGENT_CONTEXT_DIM,
    AGENT_CTX_IS_SDC,
    AGENT_CTX_IS_TARGET,
    AGENT_POINT_DIM,
    AGENT_SIZE,
    ROAD_CONTEXT_DIM,
    ROAD_CTX_IS_GOAL,
    ROAD_POINT_DIM,
    encode_agent_tokens,
    encode_road_tokens,
)
from golfer.errors import ShapeError
from golfer.model.config import ModelConfig


@dataclass(frozen=True, eq=False)
class GoalConditioning:
    """Which future states are shown to the model, and where they join.

    Attributes:
        visible_mask: (B, T) bool unmasked future states (each one valid in the batch).
        join_agents: (B,) bool the goal joins the agent set (else the road set).
    """

    visible_mask: torch.Tensor
    join_agents: torch.Tensor

    def __post_init__(self) -> None:
        if self.visible_mask.dim() != 2 or self.visible_mask.dtype != torch.bool:
            raise ShapeError(
                f"goal.visible_mask: expected a (B, T) bool tensor, got "
                f"{tuple(self.visible_mask.shape)} {self.visible_mask.dtype}"
            )
        b = self.visible_mask.shape[0]
        if tuple(self.join_agents.shape) != (b,) or self.join_agents.dtype != torch.bool:
            raise ShapeError(
                f"goal.join_agents: expected a ({b},) bool tensor, got "
                f"{tuple(self.join_agents.shape)} {self.join_agents.dtype}"
            )

    def to(self, device: torch.device | str) -> GoalConditioning:
        return GoalConditioning(self.visible_mask.to(device), self.join_agents.to(device))


def sample_goal_conditioning(
    batch: Batch, config: ModelConfig, generator: torch.Generator | None = None
) -> GoalConditioning:
    """Draw the training-time goal conditioning of ``batch``.

    With ``goal_mask_unit == "state"`` every valid future step stays visible with probability
    ``1 - goal_mask_ratio``; of those, at most ``goal_max_visible`` chosen uniformly at random are
    kept. With ``"sample"`` a sample keeps every step masked with probability
    ``goal_mask_ratio`` and otherwise shows ``goal_max_visible`` valid steps (all of them if it
    has fewer) chosen uniformly. With ``goal_enabled`` false every state is masked. The random numbers are drawn on ``generator``'s device (CPU by default)
    and moved to the batch's device, so a seeded CPU generator reproduces on any device.
    """
    valid = batch.target_future_mask
    b, t = valid.shape
    gen_device = generator.device if generator is not None else torch.device("cpu")
    keep = torch.rand((b, t), generator=generator, device=gen_device).to(valid.device)
    priority = torch.rand((b, t), generator=generator, device=gen_device).to(valid.device)
    coin = torch.rand((b,), generator=generator, device=gen_device).to(valid.device)
    keep_sample = torch.rand((b,), generator=generator, device=gen_device).to(valid.device)
    join_agents = coin < config.goal_join_agents_prob
    cap = min(config.goal_max_visible, t)
    if not config.goal_enabled or cap == 0:
        return GoalConditioning(torch.zeros_like(valid), join_agents)
    if config.goal_mask_unit == "sample":
        candidate = valid & (keep_sample >= config.goal_mask_ratio).unsqueeze(1)
    else:
        candidate = valid & (keep >= config.goal_mask_ratio)
    score = torch.where(candidate, priority, torch.full_like(priority, -1.0))
    top_score, top_index = score.topk(cap, dim=1)
    visible = torch.zeros_like(valid)
    visible.scatter_(1, top_index, top_score >= 0)
    return GoalConditioning(visible, join_agents)


def no_goal(batch: Batch) -> GoalConditioning:
    """The fully masked conditioning (what inference sees)."""
    b = batch.batch_size
    device = batch.target_future_mask.device
    return GoalConditioning(
        torch.zeros_like(batch.target_future_mask), torch.zeros(b, dtype=torch.bool, device=device)
    )


@dataclass(frozen=True, eq=False)
class GoalTokens(SceneSets):
    """The visible goal states as one extra agent and one extra polyline per sample.

    Exactly one of the two is in use per sample with a visible state (both masked otherwise).

    Attributes:
        agent_tokens: (B, 1, G, AGENT_POINT_DIM).
        agent_token_mask: (B, 1, G) bool.
        agent_context: (B, 1, AGENT_CONTEXT_DIM).
        agent_mask: (B, 1) bool.
        road_tokens: (B, 1, G, ROAD_POINT_DIM).
        road_token_mask: (B, 1, G) bool.
        road_context: (B, 1, ROAD_CONTEXT_DIM).
        road_mask: (B, 1) bool.
    """


def build_goal_tokens(batch: Batch, goal: GoalConditioning, num_tokens: int) -> GoalTokens:
    """Tokens of the visible future states of each target, in time order.

    The goal agent copies the target's size and object type from its current state; velocity and
    heading are unknown at a future state and stay zero (``cos = 1``); its time is the step's
    time after the current one. The goal polyline has zero direction and ``ROAD_CTX_IS_GOAL = 1``.
    Token slots past a sample's visible states are zeros.

    Args:
        batch: the batch the conditioning was drawn for.
        goal: visible states; at most ``num_tokens`` per sample.
        num_tokens: G, token slots per goal set (the config's ``goal_max_visible``, at least 1).

    Raises:
        ShapeError: on shape mismatch, or more visible states than ``num_tokens``.
    """
    states = _visible_states(batch, goal, num_tokens)
    has_goal = states.mask.any(dim=1)
    agent_mask = (has_goal & goal.join_agents).unsqueeze(1)
    road_mask = (has_goal & ~goal.join_agents).unsqueeze(1)
    agent_context = batch.agent_context[:, :1].clone()
    agent_context[..., AGENT_CTX_IS_TARGET] = 0.0
    agent_context[..., AGENT_CTX_IS_SDC] = 0.0
    assert agent_context.shape[-1] == AGENT_CONTEXT_DIM
    road_context = batch.agent_tokens.new_zeros(states.mask.shape[0], 1, ROAD_CONTEXT_DIM)
    road_context[..., ROAD_CTX_IS_GOAL] = 1.0
    return GoalTokens(
        agent_tokens=_goal_agent_tokens(batch, states).unsqueeze(1),
        agent_token_mask=(states.mask & agent_mask).unsqueeze(1),
        agent_context=agent_context,
        agent_mask=agent_mask,
        road_tokens=_goal_road_tokens(batch, states).unsqueeze(1),
        road_token_mask=(states.mask & road_mask).unsqueeze(1),
        road_context=road_context,
        road_mask=road_mask,
    )


@dataclass(frozen=True, eq=False)
class _VisibleStates:
    """The visible future states of each target, first G steps in time order, padded.

    Attributes:
        mask: (B, G) bool slot holds a visible state.
        xy: (B, G, 2) position, agent frame (a masked slot holds some other future step's).
        time_s: (B, G) time after the current step.
    """

    mask: torch.Tensor
    xy: torch.Tensor
    time_s: torch.Tensor


def _visible_states(batch: Batch, goal: GoalConditioning, num_tokens: int) -> _VisibleStates:
    """The visible states of ``goal`` in at most ``num_tokens`` slots (see build_goal_tokens)."""
    visible = goal.visible_mask & batch.target_future_mask
    b, t = visible.shape
    if tuple(goal.visible_mask.shape) != tuple(batch.target_future_mask.shape):
        raise ShapeError(
            f"goal.visible_mask: expected shape {tuple(batch.target_future_mask.shape)}, "
            f"got {tuple(goal.visible_mask.shape)}"
        )
    g = max(1, min(num_tokens, t))
    if num_tokens < t and bool((visible.sum(dim=1) > g).any()):
        raise ShapeError(f"goal: more than {g} visible future states in a sample")
    # A stable sort of "not visible" puts each sample's visible steps first, in time order.
    order = torch.sort((~visible).to(torch.int8), dim=1, stable=True).indices[:, :g]
    xy = torch.gather(batch.target_future_xy, 1, order.unsqueeze(-1).expand(b, g, 2))
    return _VisibleStates(
        mask=torch.gather(visible, 1, order),
        xy=xy,
        time_s=(order + 1).to(xy.dtype) * STEP_S,
    )


def _goal_agent_tokens(batch: Batch, states: _VisibleStates) -> torch.Tensor:
    """(B, G, AGENT_POINT_DIM) the visible states as tokens of the target at a later time."""
    b, g = states.mask.shape
    size = batch.agent_tokens[:, 0, -1, AGENT_SIZE].unsqueeze(1)  # (B, 1, 3)
    return encode_agent_tokens(
        batch.agent_tokens.new_empty(b, g, AGENT_POINT_DIM),
        states.mask,
        xy=(states.xy[..., 0], states.xy[..., 1]),
        velocity_xy=(0.0, 0.0),  # velocity and heading are unknown at a future state
        heading=0.0,
        size=size,
        time_s=states.time_s,
    )


def _goal_road_tokens(batch: Batch, states: _VisibleStates) -> torch.Tensor:
    """(B, G, ROAD_POINT_DIM) the visible states as points of a polyline without direction."""
    b, g = states.mask.shape
    return encode_road_tokens(
        batch.agent_tokens.new_empty(b, g, ROAD_POINT_DIM),
        states.mask,
        xy=(states.xy[..., 0], states.xy[..., 1]),
        direction_xy=(0.0, 0.0),
    )
