"""The typed model input: a batch of agent-centric samples.

Legend: B batch (one sample per target agent), A agents, P polylines, V points per polyline,
T steps, D features. Every array travels with its valid mask. All positions and directions are
in the target's agent frame (origin at the target's current position, +x along its heading).

Agent 0 of every sample is the target itself. The layout of the feature vectors (tokens and
context vectors) is :mod:`golfer.data.tokens`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import torch

from golfer.data.tokens import AGENT_CONTEXT_DIM, AGENT_POINT_DIM, ROAD_CONTEXT_DIM, ROAD_POINT_DIM
from golfer.errors import ShapeError

SetTensors = tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]
"""One input set: point tokens, their mask, the slots' context vectors, the slots' mask."""


@dataclass(frozen=True, eq=False)
class SceneSets:
    """The model's two input sets, agents and road polylines: B rows of S slots of N tokens.

    Attributes:
        agent_tokens: (B, A, N, AGENT_POINT_DIM) float point tokens.
        agent_token_mask: (B, A, N) bool valid tokens.
        agent_context: (B, A, AGENT_CONTEXT_DIM) float.
        agent_mask: (B, A) bool slot in use.
        road_tokens, road_token_mask, road_context, road_mask: the same for P polylines
            (ROAD_POINT_DIM, ROAD_CONTEXT_DIM).
    """

    agent_tokens: torch.Tensor
    agent_token_mask: torch.Tensor
    agent_context: torch.Tensor
    agent_mask: torch.Tensor
    road_tokens: torch.Tensor
    road_token_mask: torch.Tensor
    road_context: torch.Tensor
    road_mask: torch.Tensor

    @property
    def agent_set(self) -> SetTensors:
        """(tokens, token mask, context, set mask) of the agents."""
        return self.agent_tokens, self.agent_token_mask, self.agent_context, self.agent_mask

    @property
    def road_set(self) -> SetTensors:
        """(tokens, token mask, context, set mask) of the road polylines."""
        return self.road_tokens, self.road_token_mask, self.road_context, self.road_mask


@dataclass(frozen=True, eq=False)
class Batch(SceneSets):
    """B agent-centric samples, padded, as torch tensors.

    Attributes:
        agent_tokens: (B, A, T, AGENT_POINT_DIM) float history point tokens (T = 11).
        agent_token_mask: (B, A, T) bool valid history states.
        agent_context: (B, A, AGENT_CONTEXT_DIM) float.
        agent_mask: (B, A) bool agent slot in use (agent 0, the target, always).
        road_tokens: (B, P, V, ROAD_POINT_DIM) float.
        road_token_mask: (B, P, V) bool.
        road_context: (B, P, ROAD_CONTEXT_DIM) float.
        road_mask: (B, P) bool polyline slot in use (may be all false: empty roadgraph).
        target_future_xy: (B, 80, 2) float target future, agent frame (zeros where invalid).
        target_future_mask: (B, 80) bool valid future states (all false on the testing split).
        origin_xy: (B, 2) float64 world position of the agent frame's origin.
        heading: (B,) float64 world heading of the agent frame's +x axis.
        track_ids: (B,) int64.
        object_types: (B,) int64 :class:`~golfer.constants.ObjectType` of the target.
        scenario_ids: B scenario ids.
    """

    target_future_xy: torch.Tensor
    target_future_mask: torch.Tensor
    origin_xy: torch.Tensor
    heading: torch.Tensor
    track_ids: torch.Tensor
    object_types: torch.Tensor
    scenario_ids: tuple[str, ...]

    def __post_init__(self) -> None:
        b, a, t, _d = self.agent_tokens.shape
        p, v = self.road_tokens.shape[1:3]
        expect: dict[str, tuple[int, ...]] = {
            "agent_tokens": (b, a, t, AGENT_POINT_DIM),
            "agent_token_mask": (b, a, t),
            "agent_context": (b, a, AGENT_CONTEXT_DIM),
            "agent_mask": (b, a),
            "road_tokens": (b, p, v, ROAD_POINT_DIM),
            "road_token_mask": (b, p, v),
            "road_context": (b, p, ROAD_CONTEXT_DIM),
            "road_mask": (b, p),
            "target_future_mask": (b, self.target_future_mask.shape[1]),
            "target_future_xy": (b, self.target_future_mask.shape[1], 2),
            "origin_xy": (b, 2),
            "heading": (b,),
            "track_ids": (b,),
            "object_types": (b,),
        }
        for name, shape in expect.items():
            actual = tuple(getattr(self, name).shape)
            if actual != shape:
                raise ShapeError(f"batch.{name}: expected shape {shape}, got {actual}")
        for name in (
            "agent_token_mask",
            "agent_mask",
            "road_token_mask",
            "road_mask",
            "target_future_mask",
        ):
            if getattr(self, name).dtype != torch.bool:
                raise ShapeError(f"batch.{name}: expected a bool tensor")
        if len(self.scenario_ids) != b:
            raise ShapeError(f"batch.scenario_ids: expected {b} ids, got {len(self.scenario_ids)}")

    @property
    def batch_size(self) -> int:
        return int(self.agent_tokens.shape[0])

    def to(self, device: torch.device | str, non_blocking: bool = False) -> Batch:
        """The same batch with every tensor on ``device`` (float64 frame data stays float64)."""
        kwargs: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, torch.Tensor):
                value = value.to(device, non_blocking=non_blocking)
            kwargs[f.name] = value
        return Batch(**kwargs)

    def pin_memory(self) -> Batch:
        """Pinned copy, so that DataLoader(pin_memory=True) works with this custom type."""
        kwargs: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            kwargs[f.name] = value.pin_memory() if isinstance(value, torch.Tensor) else value
        return Batch(**kwargs)
