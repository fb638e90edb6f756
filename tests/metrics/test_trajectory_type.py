"""The mAP trajectory classifier (2024 and 2022 versions) and joint bucketing."""

from __future__ import annotations

import numpy as np
import pytest

from golfer.metrics.trajectory_type import (
    UNCLASSIFIABLE,
    TrajectoryType,
    classify_trajectories,
    joint_trajectory_bucket,
)

T, CUR = 91, 10


def track(dx: float, dy: float, dh: float, speed: float = 8.0, h0: float = 0.0):
    """Start at the origin with heading h0; end (last step) displaced by (dx, dy) in the start
    frame with heading h0 + dh; both states moving at ``speed``."""
    xy = np.zeros((T, 2))
    heading = np.full(T, h0)
    vel = np.zeros((T, 2))
    c, s = np.cos(h0), np.sin(h0)
    xy[CUR + 1 :] = [c * dx - s * dy, s * dx + c * dy]
    heading[CUR + 1 :] = h0 + dh
    vel[:] = [speed, 0.0]
    return xy, heading.astype(np.float32), vel, np.ones(T, bool)


@pytest.mark.parametrize(
    ("motion", "expected"),
    [
        ((1.0, 0.5, 0.0, 1.0), TrajectoryType.STATIONARY),
        ((1.0, 0.5, 0.0, 2.5), TrajectoryType.STRAIGHT),  # too fast for stationary
        ((40.0, 2.4, 0.2), TrajectoryType.STRAIGHT),
        ((40.0, -3.0, 0.2), TrajectoryType.STRAIGHT_RIGHT),
        ((40.0, 3.0, -0.2), TrajectoryType.STRAIGHT_LEFT),
        ((20.0, -15.0, -1.5), TrajectoryType.RIGHT_TURN),
        ((-2.0, -8.0, -3.0), TrajectoryType.RIGHT_U_TURN),
        ((20.0, 15.0, 1.5), TrajectoryType.LEFT_TURN),
        ((-2.0, 8.0, 3.0), TrajectoryType.LEFT_U_TURN),
        ((40.0, 0.0, 2 * np.pi + 0.1), TrajectoryType.STRAIGHT),  # heading difference wraps
        ((20.0, -15.0, 1.5), TrajectoryType.RIGHT_TURN),  # 2024: the heading sign is not checked
    ],
)
def test_classes_2024(motion: tuple[float, ...], expected: TrajectoryType) -> None:
    xy, h, v, valid = track(*motion)
    assert classify_trajectories(xy, h, v, valid, CUR) == expected


@pytest.mark.parametrize(
    ("motion", "expected"),
    [
        ((4.0, 0.5, 0.0, 1.0), TrajectoryType.STATIONARY),  # < 5 m in 2022 (2024: < 3 m)
        ((40.0, 4.0, 0.2), TrajectoryType.STRAIGHT),
        ((40.0, 0.0, 2 * np.pi + 0.1), TrajectoryType.LEFT_TURN),  # no wrap in 2022
        ((20.0, -15.0, 1.5), TrajectoryType.LEFT_TURN),  # right needs heading_diff < -pi/6
        ((-6.0, -8.0, -3.0), TrajectoryType.RIGHT_U_TURN),
        ((-2.0, -8.0, -3.0), TrajectoryType.RIGHT_TURN),  # U-turn needs dx < -5 m
    ],
)
def test_classes_2022(motion: tuple[float, ...], expected: TrajectoryType) -> None:
    xy, h, v, valid = track(*motion)
    assert classify_trajectories(xy, h, v, valid, CUR, version="2022") == expected


def test_start_frame_rotation_and_last_valid_step() -> None:
    xy, h, v, valid = track(40.0, -3.0, 0.2, h0=2.0)
    assert classify_trajectories(xy, h, v, valid, CUR) == TrajectoryType.STRAIGHT_RIGHT
    valid[CUR + 30 :] = False  # the end state is now step 39, still displaced the same way
    assert classify_trajectories(xy, h, v, valid, CUR) == TrajectoryType.STRAIGHT_RIGHT
    xy[CUR + 1 : CUR + 30] = 0.0  # ... unless that state says otherwise
    h[CUR + 1 : CUR + 30] = 2.0
    v[:] = 0.0
    assert classify_trajectories(xy, h, v, valid, CUR) == TrajectoryType.STATIONARY


def test_unclassifiable() -> None:
    xy, h, v, valid = track(40.0, 0.0, 0.0)
    valid[CUR] = False
    assert classify_trajectories(xy, h, v, valid, CUR) == UNCLASSIFIABLE
    valid[CUR] = True
    valid[CUR + 1 :] = False
    assert classify_trajectories(xy, h, v, valid, CUR) == UNCLASSIFIABLE


def test_joint_bucket_priority_and_u_turn_merge() -> None:
    c = TrajectoryType
    classes = np.array(
        [
            [c.STRAIGHT_LEFT, c.STRAIGHT_RIGHT],  # STRAIGHT_LEFT outranks STRAIGHT_RIGHT
            [c.RIGHT_TURN, c.LEFT_TURN],
            [c.LEFT_U_TURN, c.RIGHT_U_TURN],  # RIGHT_U_TURN wins, then merges into RIGHT_TURN
            [UNCLASSIFIABLE, c.STATIONARY],
            [UNCLASSIFIABLE, UNCLASSIFIABLE],
            [c.STRAIGHT, c.LEFT_U_TURN],  # the second slot is unused
        ]
    )
    mask = np.ones_like(classes, bool)
    mask[5, 1] = False
    np.testing.assert_array_equal(
        joint_trajectory_bucket(classes, mask),
        [c.STRAIGHT_LEFT, c.LEFT_TURN, c.RIGHT_TURN, c.STATIONARY, UNCLASSIFIABLE, c.STRAIGHT],
    )
