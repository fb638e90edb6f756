"""Oriented-box overlap and the box headings of predicted trajectories (overlap rate).

The official code intersects the two rectangles as convex polygons and calls it an overlap when the
intersection area is positive. For two rectangles that is the same as the separating-axis test
with strict inequalities on the four edge normals (touching edges give a zero-length projection
overlap, hence no area), provided both rectangles have a positive area; a zero-size box has no
area and never overlaps. The test is exact up to float64 rounding and needs no polygon clipping.
"""

from __future__ import annotations

import numpy as np

from golfer.geometry import rotate_into_frame


def boxes_overlap(
    center_a: np.ndarray,
    heading_a: np.ndarray,
    length_a: np.ndarray,
    width_a: np.ndarray,
    center_b: np.ndarray,
    heading_b: np.ndarray,
    length_b: np.ndarray,
    width_b: np.ndarray,
) -> np.ndarray:
    """Whether oriented boxes a and b intersect with a positive area, elementwise.

    Args:
        center_a, center_b: (..., 2) box centres, metres.
        heading_a, heading_b: (...) radians; the length runs along the heading.
        length_a, width_a, length_b, width_b: (...) metres; the sign is ignored (the official
            corners of a -1 x -1 fill-value box span a 1 m x 1 m square).

    Returns:
        (...) bool.
    """
    half_la, half_wa = np.abs(length_a) * 0.5, np.abs(width_a) * 0.5
    half_lb, half_wb = np.abs(length_b) * 0.5, np.abs(width_b) * 0.5
    d = np.asarray(center_b, np.float64) - np.asarray(center_a, np.float64)
    dx, dy = d[..., 0], d[..., 1]
    ca, sa = np.cos(heading_a), np.sin(heading_a)
    cb, sb = np.cos(heading_b), np.sin(heading_b)
    # cos/sin of the relative heading; the projections of a box on the other's axes use them.
    c = np.abs(ca * cb + sa * sb)
    s = np.abs(sa * cb - ca * sb)
    # The centres' offset along and across each box's axes.
    along_a, across_a = rotate_into_frame(dx, dy, ca, sa)
    along_b, across_b = rotate_into_frame(dx, dy, cb, sb)
    ok = np.abs(along_a) < half_la + half_lb * c + half_wb * s
    ok &= np.abs(across_a) < half_wa + half_lb * s + half_wb * c
    ok &= np.abs(along_b) < half_lb + half_la * c + half_wa * s
    ok &= np.abs(across_b) < half_wb + half_la * s + half_wa * c
    ok &= (half_la > 0) & (half_wa > 0) & (half_lb > 0) & (half_wb > 0)
    return np.asarray(ok)


def bounding_radius(length: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Half the diagonal: boxes whose centres are farther apart than the sum cannot overlap."""
    return 0.5 * np.hypot(length, width)


def trajectory_box_headings(xy: np.ndarray) -> np.ndarray:
    """Box heading of each point of predicted trajectories, as the official overlap test uses.

    The first and last points take the direction of their only segment; inner points the
    circular mean ``atan2(sin a + sin b, cos a + cos b)`` of the segments before and after. A
    zero-length segment has direction 0, so a frozen prediction gets heading 0.

    Args:
        xy: (..., P, 2) positions, P >= 2.

    Returns:
        (..., P) float64 radians.
    """
    seg = np.diff(np.asarray(xy, np.float64), axis=-2)
    direction = np.arctan2(seg[..., 1], seg[..., 0])  # (..., P-1); atan2(0, 0) = 0
    before, after = direction[..., :-1], direction[..., 1:]
    inner = np.arctan2(np.sin(before) + np.sin(after), np.cos(before) + np.cos(after))
    return np.concatenate([direction[..., :1], inner, direction[..., -1:]], axis=-1)
