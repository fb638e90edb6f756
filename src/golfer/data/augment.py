"""Training-time augmentation of batches: the mirror image of a sample.

Legend: B batch. Every sample is in its target's agent frame (+x along the target's heading), so
reflecting it across the frame's x axis (y -> -y) gives another physically consistent sample: the
same motion on the mirrored road (a right-hand-traffic scene becomes a left-hand-traffic one; lane
directions, and so the side of the road each lane runs on, are in the road tokens and mirror
with them). The target stays at the origin heading +x, so nothing but the signs of the channels
in :data:`~golfer.data.tokens.MIRRORED_AGENT_CHANNELS` and
:data:`~golfer.data.tokens.MIRRORED_ROAD_CHANNELS` and the future's y change.
"""

from __future__ import annotations

import dataclasses

import torch

from golfer.data.batch import Batch
from golfer.data.tokens import MIRRORED_AGENT_CHANNELS, MIRRORED_ROAD_CHANNELS
from golfer.errors import ShapeError


def _sign_flip(values: torch.Tensor, flip: torch.Tensor, channels: tuple[int, ...]) -> torch.Tensor:
    """``values`` (B, ..., C) with ``channels`` negated in the rows where ``flip`` (B,) is true."""
    sign = torch.ones(values.shape[-1], dtype=values.dtype, device=values.device)
    sign[list(channels)] = -1.0
    view = (-1,) + (1,) * (values.dim() - 1)
    factor = torch.where(flip.view(view), sign, torch.ones_like(sign))
    return values * factor


def mirror_batch(batch: Batch, flip: torch.Tensor) -> Batch:
    """``batch`` with the samples where ``flip`` (B,) bool is true reflected across their frame's
    x axis: agent and road tokens and the target's future, agent frame.

    Masks, context vectors (types, signal states, speed limits) and the world pose of the frame
    (``origin_xy``, ``heading``, used only to map predictions back to the world) are unchanged:
    a mirrored sample is for training, not for predicting the recorded scene.
    """
    if tuple(flip.shape) != (batch.batch_size,) or flip.dtype != torch.bool:
        raise ShapeError(f"mirror flags: expected ({batch.batch_size},) bool, got {flip.shape}")
    flip = flip.to(batch.agent_tokens.device)
    return dataclasses.replace(
        batch,
        agent_tokens=_sign_flip(batch.agent_tokens, flip, MIRRORED_AGENT_CHANNELS),
        road_tokens=_sign_flip(batch.road_tokens, flip, MIRRORED_ROAD_CHANNELS),
        target_future_xy=_sign_flip(batch.target_future_xy, flip, (1,)),
    )


def draw_mirror_flags(batch_size: int, prob: float, generator: torch.Generator) -> torch.Tensor:
    """(B,) bool: each sample mirrored with probability ``prob``."""
    return torch.rand(batch_size, generator=generator) < prob
