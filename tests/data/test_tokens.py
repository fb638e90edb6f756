"""The token layout: hand-computed tokens of hand-made states, with numpy and with torch."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import torch

from golfer.constants import (
    NUM_OBJECT_TYPES,
    LaneType,
    MapFeatureKind,
    ObjectType,
    RoadEdgeType,
    SignalState,
)
from golfer.data.tokens import (
    AGENT_CONTEXT_DIM,
    AGENT_CTX_IS_SDC,
    AGENT_CTX_IS_TARGET,
    AGENT_CTX_TYPE,
    AGENT_POINT_DIM,
    ROAD_CONTEXT_DIM,
    ROAD_CTX_EDGE_TYPE,
    ROAD_CTX_HAS_SIGNAL,
    ROAD_CTX_IS_GOAL,
    ROAD_CTX_KIND,
    ROAD_CTX_LANE_TYPE,
    ROAD_CTX_SIGNAL,
    ROAD_CTX_SPEED_LIMIT,
    ROAD_POINT_DIM,
    STORED_AGENT_CHANNELS,
    agent_context,
    agent_heading,
    encode_agent_tokens,
    encode_road_tokens,
    history_time_s,
    pack_agent_tokens,
    road_context,
    unpack_agent_tokens,
)

# A state at (3, -4) m moving at (1, 2) m/s, heading 90 degrees left of the frame's +x axis,
# 4.5 x 2 x 1.5 m, half a second before the current step.
TOKEN = [3.0, -4.0, 1.0, 2.0, 1.0, 0.0, 4.5, 2.0, 1.5, -0.5, 1.0]
"""x, y, vx, vy, sin, cos, length, width, height, time, valid."""


def state(shape: tuple[int, ...], xp: Any = np) -> dict[str, Any]:
    """The state above as arrays of ``shape``, of ``xp`` (numpy or torch)."""

    def f(v: float) -> Any:
        return xp.full(shape, v)

    return {
        "xy": (f(3.0), f(-4.0)),
        "velocity_xy": (f(1.0), f(2.0)),
        "heading": f(math.pi / 2),
        "size": xp.stack([f(4.5), f(2.0), f(1.5)], -1),
        "time_s": f(-0.5),
    }


def test_layout_covers_every_channel_once() -> None:
    assert AGENT_POINT_DIM == len(TOKEN) == 11
    assert ROAD_POINT_DIM == 4
    assert AGENT_CONTEXT_DIM == NUM_OBJECT_TYPES + 2
    road_blocks = [ROAD_CTX_KIND, ROAD_CTX_LANE_TYPE]
    assert [b.start for b in road_blocks] == [0, len(MapFeatureKind)]
    assert ROAD_CTX_IS_GOAL == ROAD_CONTEXT_DIM - 1


def test_history_time_ends_at_the_current_step() -> None:
    np.testing.assert_allclose(history_time_s(3), [-0.2, -0.1, 0.0])
    assert history_time_s(11)[0] == pytest.approx(-1.0)


def test_agent_token_numpy() -> None:
    out = encode_agent_tokens(
        np.empty((2, AGENT_POINT_DIM), np.float32), np.array([True, False]), **state((2,))
    )
    np.testing.assert_allclose(out[0], TOKEN, atol=1e-7)
    assert (out[1] == 0).all()  # masked: zeros, valid flag included


def test_agent_token_torch_with_scalars_broadcast() -> None:
    fields = {**state((2, 3), torch), "velocity_xy": (0.0, 0.0), "heading": 0.0}
    mask = torch.tensor([[True, True, False], [False, True, True]])
    out = encode_agent_tokens(torch.empty(2, 3, AGENT_POINT_DIM), mask, **fields)
    expect = torch.tensor([3.0, -4.0, 0.0, 0.0, 0.0, 1.0, 4.5, 2.0, 1.5, -0.5, 1.0])
    assert torch.equal(out[mask], expect.expand(4, -1))
    assert (out[~mask] == 0).all()


def test_agent_heading_decodes_the_encoded_angle() -> None:
    angles = np.array([-3.0, -1.0, 0.0, 1.0, 3.0])
    out = np.empty((5, AGENT_POINT_DIM))
    encode_agent_tokens(out, np.ones(5, bool), **{**state((5,)), "heading": angles})
    np.testing.assert_allclose(agent_heading(out), angles, atol=1e-12)
    assert torch.allclose(agent_heading(torch.from_numpy(out)), torch.from_numpy(angles))


def test_road_token() -> None:
    out = encode_road_tokens(
        np.empty((2, ROAD_POINT_DIM), np.float32),
        np.array([True, False]),
        xy=(np.array([5.0, 7.0]), np.array([-1.0, 2.0])),
        direction_xy=(np.array([0.6, 1.0]), np.array([0.8, 0.0])),
    )
    np.testing.assert_allclose(out, [[5.0, -1.0, 0.6, 0.8], [0, 0, 0, 0]], atol=1e-7)


def test_packed_tokens_keep_what_the_mask_does_not_imply() -> None:
    mask = np.array([[False, True, True], [True, False, True]])
    tokens = np.empty((2, 3, AGENT_POINT_DIM), np.float32)
    rng = np.random.default_rng(0)
    encode_agent_tokens(
        tokens,
        mask,
        xy=(rng.normal(size=(2, 3)), rng.normal(size=(2, 3))),
        velocity_xy=(rng.normal(size=(2, 3)), rng.normal(size=(2, 3))),
        heading=rng.normal(size=(2, 3)),
        size=rng.normal(size=(2, 3, 3)),
        time_s=history_time_s(3),
    )
    packed = pack_agent_tokens(tokens, mask)
    assert packed.shape == (4, len(STORED_AGENT_CHANNELS)) == (4, AGENT_POINT_DIM - 2)
    np.testing.assert_array_equal(unpack_agent_tokens(packed, mask), tokens)


def test_agent_context() -> None:
    types = np.array([ObjectType.VEHICLE, ObjectType.CYCLIST, ObjectType.PEDESTRIAN])
    ctx = agent_context(types, np.array([False, True, False]), np.array([True, True, False]))
    expect = np.zeros((3, AGENT_CONTEXT_DIM), np.float32)
    expect[0, AGENT_CTX_TYPE.start + ObjectType.VEHICLE] = 1.0
    expect[0, AGENT_CTX_IS_TARGET] = 1.0
    expect[1, AGENT_CTX_TYPE.start + ObjectType.CYCLIST] = 1.0
    expect[1, AGENT_CTX_IS_SDC] = 1.0
    np.testing.assert_array_equal(ctx, expect)  # slot 2 unused: zeros


def test_road_context() -> None:
    kinds = np.array([MapFeatureKind.LANE, MapFeatureKind.ROAD_EDGE], np.int8)
    types = np.array([LaneType.FREEWAY, RoadEdgeType.MEDIAN], np.int8)
    signals = np.array([SignalState.STOP, -1], np.int8)
    ctx = road_context(kinds, types, signals, np.array([15.0, 0.0]), np.array([True, True]))
    expect = np.zeros((2, ROAD_CONTEXT_DIM), np.float32)
    expect[0, ROAD_CTX_KIND.start + MapFeatureKind.LANE] = 1.0
    expect[0, ROAD_CTX_LANE_TYPE.start + LaneType.FREEWAY] = 1.0
    expect[0, ROAD_CTX_SIGNAL.start + SignalState.STOP] = 1.0
    expect[0, ROAD_CTX_HAS_SIGNAL] = 1.0
    expect[0, ROAD_CTX_SPEED_LIMIT] = 0.5  # 15 m/s over the 30 m/s scale
    expect[1, ROAD_CTX_KIND.start + MapFeatureKind.ROAD_EDGE] = 1.0
    expect[1, ROAD_CTX_EDGE_TYPE.start + RoadEdgeType.MEDIAN] = 1.0
    np.testing.assert_array_equal(ctx, expect)
