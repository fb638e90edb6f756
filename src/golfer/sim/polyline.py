"""Vectorised polyline operations on flat (CSR) point sets: resampling and lateral offsets.

Legend: N points, F polylines. A set of polylines is ``points`` (N, 2) with ``offsets`` (F + 1,):
polyline ``f`` is ``points[offsets[f]:offsets[f + 1]]``.
"""

from __future__ import annotations

import numpy as np

from golfer.csr import offsets_from_counts


def resample(
    points: np.ndarray, offsets: np.ndarray, spacing_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Resample every polyline at (about) ``spacing_m`` along its arc length, ends kept.

    Args:
        points: (N, 2) float64.
        offsets: (F + 1,) int64; every polyline has at least two points.
        spacing_m: target distance between consecutive points.

    Returns:
        (points (N', 2), offsets (F + 1,)) of the resampled set; each polyline keeps its first and
        last point and gets ``max(2, ceil(length / spacing_m) + 1)`` evenly spaced points.
    """
    counts = np.diff(offsets)
    if np.any(counts < 2):
        raise ValueError("resample: every polyline needs at least two points")
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    # Segments that join the last point of one polyline to the first of the next are not part
    # of either polyline; zero length keeps the global arc length flat across them.
    seg[offsets[1:-1] - 1] = 0.0
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    start = arc[offsets[:-1]]
    length = arc[offsets[1:] - 1] - start
    n_new = np.maximum(2, np.ceil(length / spacing_m).astype(np.int64) + 1)
    new_offsets = offsets_from_counts(n_new)
    owner = np.repeat(np.arange(len(n_new)), n_new)
    local = np.arange(new_offsets[-1]) - new_offsets[owner]
    s = start[owner] + length[owner] * (local / (n_new[owner] - 1))
    seg_index = np.searchsorted(arc, s, side="right") - 1
    seg_index = np.clip(seg_index, offsets[owner], offsets[owner + 1] - 2)
    d = seg[seg_index]
    t = np.where(d > 0, (s - arc[seg_index]) / np.where(d > 0, d, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)[:, None]
    out = points[seg_index] * (1.0 - t) + points[seg_index + 1] * t
    return out, new_offsets


def offset_left(points: np.ndarray, distance_m: float) -> np.ndarray:
    """One polyline shifted ``distance_m`` to its left (negative: to its right).

    Args:
        points: (V, 2) float64, V >= 2.

    Returns:
        (V, 2) float64; each vertex moves along the mean normal of its adjacent segments.
    """
    d = np.diff(points, axis=0)
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    d = d / np.where(norm > 0, norm, 1.0)
    tangent = np.empty_like(points)
    tangent[0] = d[0]
    tangent[-1] = d[-1]
    tangent[1:-1] = d[:-1] + d[1:]
    tn = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = tangent / np.where(tn > 1e-9, tn, 1.0)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    return points + distance_m * normal


def parse_shape(text: str) -> np.ndarray:
    """(V, 2) float64 points of a SUMO ``shape`` attribute ``"x,y x,y ..."`` (z is dropped)."""
    values = [p.split(",") for p in text.split()]
    return np.array([[float(v[0]), float(v[1])] for v in values], dtype=np.float64)
