"""Frame transforms: hand-checkable poses and exact inverses."""

from __future__ import annotations

import numpy as np

from golfer.geometry import (
    agent_to_world,
    rotate_into_frame,
    rotate_vectors,
    world_to_agent,
    wrap_angle,
)


def test_target_pose_maps_to_origin() -> None:
    origin = np.array([[10.0, 5.0]])
    heading = np.array([np.pi / 2])
    assert np.allclose(world_to_agent(np.array([[10.0, 5.0]]), origin, heading), [[0.0, 0.0]])
    # A point 3 m ahead of a target heading +90 degrees (north) lies on +x.
    ahead = world_to_agent(np.array([[10.0, 8.0]]), origin, heading)
    assert np.allclose(ahead, [[3.0, 0.0]])
    # A point to its left (west) lies on +y.
    assert np.allclose(world_to_agent(np.array([[8.0, 5.0]]), origin, heading), [[0.0, 2.0]])


def test_inverse_and_broadcast() -> None:
    rng = np.random.default_rng(0)
    origin = rng.normal(size=(4, 2)) * 100
    heading = rng.uniform(-4, 4, size=4)
    pts = rng.normal(size=(4, 7, 3, 2)) * 50
    back = agent_to_world(world_to_agent(pts, origin, heading), origin, heading)
    assert np.allclose(back, pts)


def test_rotate_vectors_and_wrap() -> None:
    v = rotate_vectors(np.array([[0.0, 2.0]]), np.array([np.pi / 2]))
    assert np.allclose(v, [[2.0, 0.0]])
    assert np.allclose(
        wrap_angle(np.array([np.pi, -np.pi, 3 * np.pi / 2])), [-np.pi, -np.pi, -np.pi / 2]
    )


def test_rotate_into_frame_by_hand_and_in_the_inputs_dtype() -> None:
    # A frame heading north (+y): a world vector pointing north is its +x, east is its -y.
    c, s = np.float32(0.0), np.float32(1.0)
    x, y = rotate_into_frame(np.float32([0.0, 3.0]), np.float32([2.0, 0.0]), c, s)
    assert x.tolist() == [2.0, 0.0] and y.tolist() == [0.0, -3.0]
    assert x.dtype == np.float32 and y.dtype == np.float32
    back_x, back_y = rotate_into_frame(x, y, c, -s)
    assert back_x.tolist() == [0.0, 3.0] and back_y.tolist() == [2.0, 0.0]
