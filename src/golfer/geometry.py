"""Rigid 2-D transforms between the world frame and an agent frame.

The agent frame of a target has its origin at the target's current position and its +x axis along
the target's current heading. Functions broadcast over leading axes and work on numpy arrays.
"""

from __future__ import annotations

import numpy as np


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def rotation_matrices(heading: np.ndarray) -> np.ndarray:
    """(..., 2, 2) matrices rotating vectors by ``heading`` radians (agent -> world)."""
    c, s = np.cos(heading), np.sin(heading)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def world_to_agent(xy_world: np.ndarray, origin_xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Points (B, ..., 2) in the world frame to the frames given by origin (B, 2) and heading (B,)."""
    origin = np.asarray(origin_xy)
    h = np.asarray(heading)
    extra = xy_world.ndim - origin.ndim
    shape = origin.shape[:-1] + (1,) * extra
    c = np.cos(h).reshape(shape)
    s = np.sin(h).reshape(shape)
    d = xy_world - origin.reshape((*shape, 2))
    x, y = d[..., 0], d[..., 1]
    return np.stack([c * x + s * y, -s * x + c * y], axis=-1)


def agent_to_world(xy_agent: np.ndarray, origin_xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Inverse of :func:`world_to_agent`: points (B, ..., 2) in agent frames to the world frame."""
    origin = np.asarray(origin_xy)
    h = np.asarray(heading)
    extra = xy_agent.ndim - origin.ndim
    shape = origin.shape[:-1] + (1,) * extra
    c = np.cos(h).reshape(shape)
    s = np.sin(h).reshape(shape)
    x, y = xy_agent[..., 0], xy_agent[..., 1]
    out = np.stack([c * x - s * y, s * x + c * y], axis=-1)
    return out + origin.reshape((*shape, 2))


def rotate_vectors(v_world: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Direction or velocity vectors (B, ..., 2) from the world frame into agent frames (B,)."""
    return world_to_agent(v_world, np.zeros((*np.shape(heading), 2)), heading)
