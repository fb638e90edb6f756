"""The token layout: which channel of a token is what, how a state becomes a token, and back.

Legend: A agents, P polylines, V points per polyline, T steps, D features; ``...`` any leading
dimensions. Positions and directions are in the target's agent frame (origin at the target's
current position, +x along its heading): the frame change itself is :mod:`golfer.geometry`'s.

This module is the one contract between the feature pipeline (:mod:`golfer.data.features`), the
cache (:mod:`golfer.data.cache`, which stores only the channels a mask does not imply), the
collation of context vectors (:mod:`golfer.data.collate`), the goal tokens the model adds
(:mod:`golfer.model.goal`) and the model, which reads channels by these names. Nothing else
writes a token channel by number.

The encoders fill arrays of either kind, numpy (features, cache) or torch (goal tokens, test
batches), in place, so that one piece of code says how a state is encoded whatever the caller's
array library; every encoded token is zero where its mask is false.
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np
import torch

from golfer.constants import (
    NUM_MAP_FEATURE_KINDS,
    NUM_OBJECT_TYPES,
    NUM_SIGNAL_STATES,
    STEP_S,
    LaneType,
    MapFeatureKind,
    RoadEdgeType,
    RoadLineType,
)

Array = TypeVar("Array", np.ndarray, torch.Tensor)
"""A numpy array or a torch tensor (one kind per call)."""

# --- agent point tokens: one per history step --------------------------------------------------
AGENT_X, AGENT_Y = 0, 1  # position, m
AGENT_VX, AGENT_VY = 2, 3  # velocity, m/s
AGENT_SIN_HEADING, AGENT_COS_HEADING = 4, 5  # heading relative to the frame's +x axis
AGENT_LENGTH, AGENT_WIDTH, AGENT_HEIGHT = 6, 7, 8  # m
AGENT_TIME = 9  # seconds relative to the current step (-1.0 ... 0.0; > 0 for future tokens)
AGENT_VALID = 10  # 1.0 for a valid state
AGENT_POINT_DIM = 11
AGENT_SIZE = slice(AGENT_LENGTH, AGENT_HEIGHT + 1)  # length, width, height
AGENT_VELOCITY = slice(AGENT_VX, AGENT_VY + 1)

STORED_AGENT_CHANNELS = np.array(
    [c for c in range(AGENT_POINT_DIM) if c not in (AGENT_TIME, AGENT_VALID)]
)
"""Channels of a history token that its mask does not imply (time and valid are implied)."""

# --- agent context vector ----------------------------------------------------------------------
AGENT_CTX_TYPE = slice(0, NUM_OBJECT_TYPES)  # one-hot ObjectType
AGENT_CTX_IS_TARGET = NUM_OBJECT_TYPES
AGENT_CTX_IS_SDC = NUM_OBJECT_TYPES + 1
AGENT_CONTEXT_DIM = NUM_OBJECT_TYPES + 2

# --- road point tokens ---------------------------------------------------------------------------
ROAD_X, ROAD_Y = 0, 1  # position, m
ROAD_DIR_X, ROAD_DIR_Y = 2, 3  # unit direction to the next point (last point: from the previous)
ROAD_POINT_DIM = 4
ROAD_XY = [ROAD_X, ROAD_Y]
ROAD_DIRECTION = [ROAD_DIR_X, ROAD_DIR_Y]

# --- the mirror image across the frame's x axis (y -> -y): the channels whose sign flips ------
MIRRORED_AGENT_CHANNELS = (AGENT_Y, AGENT_VY, AGENT_SIN_HEADING)
"""Agent token channels that change sign when the scene is reflected across the x axis."""
MIRRORED_ROAD_CHANNELS = (ROAD_Y, ROAD_DIR_Y)
"""Road token channels that change sign when the scene is reflected across the x axis."""

# --- road context vector -------------------------------------------------------------------------
SPEED_LIMIT_SCALE_MPS = 30.0
"""Speed limits enter the road context divided by this."""

_o = 0
ROAD_CTX_KIND = slice(_o, _o + NUM_MAP_FEATURE_KINDS)  # one-hot MapFeatureKind
_o += NUM_MAP_FEATURE_KINDS
ROAD_CTX_LANE_TYPE = slice(_o, _o + len(LaneType))  # one-hot, lanes only
_o += len(LaneType)
ROAD_CTX_LINE_TYPE = slice(_o, _o + len(RoadLineType))  # one-hot, road lines only
_o += len(RoadLineType)
ROAD_CTX_EDGE_TYPE = slice(_o, _o + len(RoadEdgeType))  # one-hot, road edges only
_o += len(RoadEdgeType)
ROAD_CTX_SIGNAL = slice(_o, _o + NUM_SIGNAL_STATES)  # one-hot signal state at the current step
_o += NUM_SIGNAL_STATES
ROAD_CTX_HAS_SIGNAL = _o  # 1.0 where the lane is controlled by a signal at the current step
_o += 1
ROAD_CTX_SPEED_LIMIT = _o  # lane speed limit in m/s / SPEED_LIMIT_SCALE_MPS (0 where unknown)
_o += 1
ROAD_CTX_IS_GOAL = _o  # 1.0 for the masked-goal token the model adds (never set by features)
_o += 1
ROAD_CONTEXT_DIM = _o
del _o

NO_SIGNAL = -1
"""``road_signal_states`` code of a polyline no traffic signal controls at the current step."""


def history_time_s(num_steps: int) -> np.ndarray:
    """(T,) float64 time of each history step relative to the current (last) one, seconds."""
    return (np.arange(num_steps) - (num_steps - 1)) * STEP_S


def _sin_cos(angle: Array | float) -> tuple[Array | float, Array | float]:
    if isinstance(angle, torch.Tensor):
        return angle.sin(), angle.cos()
    return np.sin(angle), np.cos(angle)


def _zero_invalid(out: Array, mask: Array) -> None:
    # A multiplication, not a select: the tokens are the same bytes as they always were
    # (a negative value times 0 stays -0.0).
    out *= mask[..., None]


def encode_agent_tokens(
    out: Array,
    mask: Array,
    *,
    xy: tuple[Array, Array],
    velocity_xy: tuple[Array | float, Array | float],
    heading: Array | float,
    size: Array,
    time_s: Array,
) -> Array:
    """Fill (..., AGENT_POINT_DIM) ``out`` with agent states; zeros where (...) ``mask`` is false.

    ``xy`` and ``velocity_xy`` are (x, y) pairs; ``heading`` is relative to the frame's +x axis,
    radians (0 where unknown: ``cos = 1``); ``size`` is (..., 3) length, width, height. Every
    field broadcasts to ``out.shape[:-1]`` (``size`` to ``out[..., AGENT_SIZE]``). Returns ``out``.
    """
    out[..., AGENT_X], out[..., AGENT_Y] = xy
    out[..., AGENT_VX], out[..., AGENT_VY] = velocity_xy
    out[..., AGENT_SIN_HEADING], out[..., AGENT_COS_HEADING] = _sin_cos(heading)
    out[..., AGENT_SIZE] = size
    out[..., AGENT_TIME] = time_s
    out[..., AGENT_VALID] = 1.0
    _zero_invalid(out, mask)
    return out


def encode_road_tokens(
    out: Array,
    mask: Array,
    *,
    xy: tuple[Array, Array],
    direction_xy: tuple[Array | float, Array | float],
) -> Array:
    """Fill (..., ROAD_POINT_DIM) ``out`` with road points; zeros where (...) ``mask`` is false.

    ``xy`` and ``direction_xy`` are (x, y) pairs broadcasting to ``out.shape[:-1]``.
    """
    out[..., ROAD_X], out[..., ROAD_Y] = xy
    out[..., ROAD_DIR_X], out[..., ROAD_DIR_Y] = direction_xy
    _zero_invalid(out, mask)
    return out


def agent_heading(tokens: Array) -> Array:
    """(...) heading of agent tokens relative to the frame's +x axis, radians in (-pi, pi]."""
    sin, cos = tokens[..., AGENT_SIN_HEADING], tokens[..., AGENT_COS_HEADING]
    if isinstance(tokens, torch.Tensor):
        return torch.atan2(sin, cos)
    return np.arctan2(sin, cos)


def pack_agent_tokens(tokens: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(n, len(STORED_AGENT_CHANNELS)) channels of the n valid tokens of (..., T, D) ``tokens``."""
    return tokens[mask][:, STORED_AGENT_CHANNELS]


def unpack_agent_tokens(states: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(..., T, AGENT_POINT_DIM) float32 history tokens from :func:`pack_agent_tokens` output.

    ``mask`` (..., T) says which history steps the n ``states`` rows fill, in order; the time
    channel is the step's place in the history (the last step is the current one).
    """
    tokens = np.zeros((*mask.shape, AGENT_POINT_DIM), np.float32)
    tokens[..., AGENT_TIME] = history_time_s(mask.shape[-1])
    tokens[..., AGENT_VALID] = 1.0
    _zero_invalid(tokens, mask)
    valid = tokens[mask]
    valid[:, STORED_AGENT_CHANNELS] = states
    tokens[mask] = valid
    return tokens


def agent_context(types: np.ndarray, is_sdc: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(..., A, AGENT_CONTEXT_DIM) float32 context from (..., A) type codes and flags.

    Slot 0 is the target; unused slots (``mask`` false) are zeros.
    """
    out = np.zeros((*types.shape, AGENT_CONTEXT_DIM), np.float32)
    type_dim = AGENT_CTX_TYPE.stop - AGENT_CTX_TYPE.start
    out[..., AGENT_CTX_TYPE] = np.eye(type_dim, dtype=np.float32)[np.clip(types, 0, type_dim - 1)]
    out[..., 0, AGENT_CTX_IS_TARGET] = 1.0
    out[..., AGENT_CTX_IS_SDC] = is_sdc
    out[~mask] = 0.0
    return out


def _one_hot_where(out: np.ndarray, block: slice, codes: np.ndarray, where: np.ndarray) -> None:
    dim = block.stop - block.start
    hot = np.eye(dim, dtype=np.float32)[np.clip(codes, 0, dim - 1)]
    out[..., block] = np.where(where[..., None], hot, 0.0)


def road_context(
    kinds: np.ndarray,
    types: np.ndarray,
    signal_states: np.ndarray,
    speed_limit_mps: np.ndarray,
    mask: np.ndarray,
) -> np.ndarray:
    """(..., P, ROAD_CONTEXT_DIM) float32 context from (..., P) codes; zeros where ``mask`` is false.

    ``types`` is a lane, road-line or road-edge type, by ``kinds``; ``signal_states`` is
    :data:`NO_SIGNAL` where a polyline has no signal.
    """
    out = np.zeros((*kinds.shape, ROAD_CONTEXT_DIM), np.float32)
    kinds = kinds.astype(np.int64)
    types = types.astype(np.int64)
    _one_hot_where(out, ROAD_CTX_KIND, kinds, np.ones_like(mask))
    _one_hot_where(out, ROAD_CTX_LANE_TYPE, types, kinds == MapFeatureKind.LANE)
    _one_hot_where(out, ROAD_CTX_LINE_TYPE, types, kinds == MapFeatureKind.ROAD_LINE)
    _one_hot_where(out, ROAD_CTX_EDGE_TYPE, types, kinds == MapFeatureKind.ROAD_EDGE)
    has_signal = signal_states != NO_SIGNAL
    _one_hot_where(out, ROAD_CTX_SIGNAL, signal_states.astype(np.int64), has_signal)
    out[..., ROAD_CTX_HAS_SIGNAL] = has_signal
    out[..., ROAD_CTX_SPEED_LIMIT] = speed_limit_mps / SPEED_LIMIT_SCALE_MPS
    out[~mask] = 0.0
    return out
