"""Rigid 2-D transforms between the world frame and an agent frame.

The agent frame of a target has its origin at the target's current position and its +x axis along
the target's current heading. Functions broadcast over leading axes and work on numpy arrays.
"""

from __future__ import annotations

import numpy as np


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def rotate_into_frame(
    x: np.ndarray, y: np.ndarray, cos_h: np.ndarray, sin_h: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World-frame vector components (x, y) in a frame whose +x axis has heading (cos_h, sin_h).

    The one place the rotation is written; the arithmetic stays in the inputs' dtype (the
    feature pipeline rotates float32 road points). With ``-sin_h`` it rotates back to the world.
    """
    return cos_h * x + sin_h * y, cos_h * y - sin_h * x


def _frames(
    points: np.ndarray, origin_xy: np.ndarray, heading: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Origin (B, 1.., 2), cos and sin (B, 1..) of the frames, broadcastable against points."""
    origin = np.asarray(origin_xy)
    h = np.asarray(heading)
    shape = origin.shape[:-1] + (1,) * (points.ndim - origin.ndim)
    return origin.reshape((*shape, 2)), np.cos(h).reshape(shape), np.sin(h).reshape(shape)


def world_to_agent(xy_world: np.ndarray, origin_xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Points (B, ..., 2) in the world frame to the frames given by origin (B, 2) and heading (B,)."""
    origin, c, s = _frames(xy_world, origin_xy, heading)
    d = xy_world - origin
    return np.stack(rotate_into_frame(d[..., 0], d[..., 1], c, s), axis=-1)


def agent_to_world(xy_agent: np.ndarray, origin_xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Inverse of :func:`world_to_agent`: points (B, ..., 2) in agent frames to the world frame."""
    origin, c, s = _frames(xy_agent, origin_xy, heading)
    x_world, y_world = rotate_into_frame(xy_agent[..., 0], xy_agent[..., 1], c, -s)
    return np.stack([x_world, y_world], axis=-1) + origin


def rotate_vectors(v_world: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Direction or velocity vectors (B, ..., 2) from the world frame into agent frames (B,)."""
    return world_to_agent(v_world, np.zeros((*np.shape(heading), 2)), heading)
