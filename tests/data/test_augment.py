"""Mirror augmentation: a mirrored sample is the sample of the mirrored states, token for token."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from golfer_testing.synthetic import random_batch

from golfer.data.augment import draw_mirror_flags, mirror_batch
from golfer.data.tokens import (
    AGENT_POINT_DIM,
    ROAD_POINT_DIM,
    encode_agent_tokens,
    encode_road_tokens,
)
from golfer.errors import ShapeError


def _agent_token(x: float, y: float, vx: float, vy: float, heading: float) -> torch.Tensor:
    out = torch.zeros(1, AGENT_POINT_DIM)
    encode_agent_tokens(
        out,
        torch.ones(1),
        xy=(torch.tensor([x]), torch.tensor([y])),
        velocity_xy=(torch.tensor([vx]), torch.tensor([vy])),
        heading=torch.tensor([heading]),
        size=torch.tensor([[4.5, 2.0, 1.5]]),
        time_s=torch.tensor([-0.3]),
    )
    return out[0]


def _road_token(x: float, y: float, dx: float, dy: float) -> torch.Tensor:
    out = torch.zeros(1, ROAD_POINT_DIM)
    encode_road_tokens(
        out,
        torch.ones(1),
        xy=(torch.tensor([x]), torch.tensor([y])),
        direction_xy=(torch.tensor([dx]), torch.tensor([dy])),
    )
    return out[0]


def test_mirror_is_the_encoding_of_the_mirrored_state() -> None:
    batch = random_batch(batch_size=2, generator=torch.Generator().manual_seed(0))
    agent = _agent_token(3.0, 1.5, 4.0, -2.0, 0.7)
    road = _road_token(10.0, -4.0, 0.6, 0.8)
    tokens = batch.agent_tokens.clone()
    tokens[:, 0, 0] = agent
    roads = batch.road_tokens.clone()
    roads[:, 0, 0] = road
    future = batch.target_future_xy.clone()
    future[:, 0] = torch.tensor([1.0, 2.0])
    batch = mirror_batch(
        dataclasses.replace(batch, agent_tokens=tokens, road_tokens=roads, target_future_xy=future),
        torch.tensor([True, False]),
    )
    # Reflection across the x axis: (x, y) -> (x, -y), heading h -> -h.
    torch.testing.assert_close(batch.agent_tokens[0, 0, 0], _agent_token(3.0, -1.5, 4.0, 2.0, -0.7))
    torch.testing.assert_close(batch.road_tokens[0, 0, 0], _road_token(10.0, 4.0, 0.6, -0.8))
    torch.testing.assert_close(batch.target_future_xy[0, 0], torch.tensor([1.0, -2.0]))
    # The unflipped sample is untouched.
    torch.testing.assert_close(batch.agent_tokens[1, 0, 0], agent)
    torch.testing.assert_close(batch.road_tokens[1, 0, 0], road)
    torch.testing.assert_close(batch.target_future_xy[1, 0], torch.tensor([1.0, 2.0]))


def test_mirror_twice_is_the_identity_and_keeps_masks() -> None:
    batch = random_batch(batch_size=4, generator=torch.Generator().manual_seed(1))
    flip = torch.tensor([True, False, True, True])
    twice = mirror_batch(mirror_batch(batch, flip), flip)
    for name in ("agent_tokens", "road_tokens", "target_future_xy"):
        assert torch.equal(getattr(twice, name), getattr(batch, name)), name
    once = mirror_batch(batch, flip)
    for name in ("agent_token_mask", "road_mask", "agent_context", "road_context", "heading"):
        assert torch.equal(getattr(once, name), getattr(batch, name)), name


def test_mirror_flags_follow_the_probability() -> None:
    g = torch.Generator().manual_seed(0)
    assert not draw_mirror_flags(100, 0.0, g).any()
    assert draw_mirror_flags(100, 1.0, g).all()
    share = draw_mirror_flags(20_000, 0.5, g).float().mean().item()
    assert math.isclose(share, 0.5, abs_tol=0.02)


def test_mirror_rejects_bad_flags() -> None:
    batch = random_batch(batch_size=2)
    with pytest.raises(ShapeError, match="mirror flags"):
        mirror_batch(batch, torch.tensor([True]))
