"""Ground-truth trajectory classes that bucket mAP (the official ``ClassifyTrack``).

The class depends on the ground truth only: the current state and the last valid future state.
Thresholds are hard-coded in the official code (not part of the config); two versions exist,
``"2024"`` (current) and ``"2022"`` (the 2022/2023 leaderboards).
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from golfer.geometry import rotate_into_frame

UNCLASSIFIABLE = -1
"""Class of an agent without a valid current state or without a valid future state."""


class TrajectoryType(IntEnum):
    """``MotionMetricsBundle`` trajectory classes (enum values of the official code)."""

    STATIONARY = 0
    STRAIGHT = 1
    STRAIGHT_LEFT = 2
    STRAIGHT_RIGHT = 3
    LEFT_U_TURN = 4
    LEFT_TURN = 5
    RIGHT_U_TURN = 6
    RIGHT_TURN = 7


NUM_TRAJECTORY_TYPES = len(TrajectoryType)

# Priority of each class (indexed by enum value) when a joint prediction holds several agents.
_PRIORITY = np.array([0, 1, 3, 2, 6, 5, 7, 4], dtype=np.int64)
_BY_PRIORITY = np.argsort(_PRIORITY)

_MAX_SPEED_STATIONARY_MPS = 2.0
_MAX_HEADING_DIFF_STRAIGHT_RAD = np.pi / 6.0


def classify_trajectories(
    xy: np.ndarray,
    heading: np.ndarray,
    velocity_xy: np.ndarray,
    valid: np.ndarray,
    current_step: int,
    version: str = "2024",
) -> np.ndarray:
    """Trajectory class of each track.

    Args:
        xy: (..., T, 2) positions.
        heading: (..., T) yaw, radians.
        velocity_xy: (..., T, 2) m/s.
        valid: (..., T) bool.
        current_step: index of the current state.
        version: ``"2024"`` or ``"2022"`` classifier thresholds.

    Returns:
        (...) int64 :class:`TrajectoryType` values, :data:`UNCLASSIFIABLE` where undefined.
    """
    ok, max_speed, final_disp, dx, dy, raw_diff = _motion(
        xy, heading, velocity_xy, valid, current_step
    )
    rules = _rules(version, max_speed, final_disp, dx, dy, raw_diff)
    out = np.full(np.shape(ok), int(TrajectoryType.LEFT_TURN), dtype=np.int64)
    # First matching rule wins: apply them in reverse so earlier rules overwrite later ones.
    for cond, cls in reversed(rules):
        out = np.where(cond, int(cls), out)
    return np.where(ok, out, UNCLASSIFIABLE)


def _motion(
    xy: np.ndarray,
    heading: np.ndarray,
    velocity_xy: np.ndarray,
    valid: np.ndarray,
    current_step: int,
) -> tuple[np.ndarray, ...]:
    """From the current step to the last valid one: where defined, max speed, displacement
    (length, and x/y in the current frame) and the raw heading change (float32 as official)."""
    t = valid.shape[-1]
    future_valid = valid[..., current_step + 1 :]
    has_future = future_valid.any(-1)
    # Last valid future step: search from the end.
    last = t - 1 - np.argmax(future_valid[..., ::-1], axis=-1)
    ok = has_future & valid[..., current_step]
    end = np.where(ok, last, current_step)[..., None]

    def at_end(a: np.ndarray) -> np.ndarray:
        return np.take_along_axis(a, end, axis=-1)[..., 0]

    x0, y0 = (
        xy[..., current_step, 0].astype(np.float64),
        xy[..., current_step, 1].astype(np.float64),
    )
    x1 = at_end(xy[..., 0]).astype(np.float64)
    y1 = at_end(xy[..., 1]).astype(np.float64)
    h0 = heading[..., current_step].astype(np.float64)
    h1 = at_end(heading).astype(np.float64)
    v0 = np.hypot(velocity_xy[..., current_step, 0], velocity_xy[..., current_step, 1])
    v1 = np.hypot(at_end(velocity_xy[..., 0]), at_end(velocity_xy[..., 1]))
    max_speed = np.maximum(v0, v1).astype(np.float64)

    dx0, dy0 = x1 - x0, y1 - y0
    final_disp = np.hypot(dx0, dy0)
    dx, dy = rotate_into_frame(dx0, dy0, np.cos(h0), np.sin(h0))  # in the current frame
    raw_diff = (np.asarray(h1, np.float32) - np.asarray(h0, np.float32)).astype(np.float64)
    return ok, max_speed, final_disp, dx, dy, raw_diff


def _rules(
    version: str,
    max_speed: np.ndarray,
    final_disp: np.ndarray,
    dx: np.ndarray,
    dy: np.ndarray,
    raw_diff: np.ndarray,
) -> list[tuple[np.ndarray, TrajectoryType]]:
    """(condition, class) in priority order, with the thresholds of the classifier version."""
    if version == "2024":
        heading_diff = (raw_diff + np.pi) % (2.0 * np.pi) - np.pi
        straight = np.abs(heading_diff) < _MAX_HEADING_DIFF_STRAIGHT_RAD
        rules = [
            (
                (max_speed < _MAX_SPEED_STATIONARY_MPS) & (final_disp < 3.0),
                TrajectoryType.STATIONARY,
            ),
            (straight & (np.abs(dy) < 2.5), TrajectoryType.STRAIGHT),
            (straight & (dy < 0), TrajectoryType.STRAIGHT_RIGHT),
            (straight, TrajectoryType.STRAIGHT_LEFT),
            ((dy < 0) & (dx < 0), TrajectoryType.RIGHT_U_TURN),
            (dy < 0, TrajectoryType.RIGHT_TURN),
            (dx < 0, TrajectoryType.LEFT_U_TURN),
        ]
    elif version == "2022":
        heading_diff = raw_diff
        straight = np.abs(heading_diff) < _MAX_HEADING_DIFF_STRAIGHT_RAD
        right = (heading_diff < -_MAX_HEADING_DIFF_STRAIGHT_RAD) & (dy < 0)
        rules = [
            (
                (max_speed < _MAX_SPEED_STATIONARY_MPS) & (final_disp < 5.0),
                TrajectoryType.STATIONARY,
            ),
            (straight & (np.abs(dy) < 5.0), TrajectoryType.STRAIGHT),
            (straight & (dy < 0), TrajectoryType.STRAIGHT_RIGHT),
            (straight, TrajectoryType.STRAIGHT_LEFT),
            (right & (dx < -5.0), TrajectoryType.RIGHT_U_TURN),
            (right, TrajectoryType.RIGHT_TURN),
            (dx < -5.0, TrajectoryType.LEFT_U_TURN),
        ]
    else:
        raise ValueError(f"version: expected '2024' or '2022', got {version!r}")
    return rules


def joint_trajectory_bucket(classes: np.ndarray, agent_mask: np.ndarray) -> np.ndarray:
    """mAP bucket of joint predictions from the classes of their agents.

    The highest-priority class among classifiable agents wins; RIGHT_U_TURN then merges into
    RIGHT_TURN (so bucket 6 is always empty).

    Args:
        classes: (G, N) int64 per-agent classes (:data:`UNCLASSIFIABLE` allowed).
        agent_mask: (G, N) bool, agents in use.

    Returns:
        (G,) int64 bucket in 0..7, or :data:`UNCLASSIFIABLE` if no agent is classifiable.
    """
    usable = agent_mask & (classes >= 0)
    prio = np.where(usable, _PRIORITY[np.clip(classes, 0, None)], -1)
    best = prio.max(axis=-1, initial=-1)
    bucket = np.where(best >= 0, _BY_PRIORITY[np.clip(best, 0, None)], UNCLASSIFIABLE)
    return np.where(bucket == TrajectoryType.RIGHT_U_TURN, int(TrajectoryType.RIGHT_TURN), bucket)
