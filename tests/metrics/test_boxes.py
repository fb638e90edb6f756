"""Oriented-box overlap and predicted box headings."""

from __future__ import annotations

import numpy as np
import pytest

from golfer.metrics.boxes import boxes_overlap, trajectory_box_headings


def _one(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    """a, b = (x, y, heading, length, width)."""
    return bool(
        boxes_overlap(
            np.array(a[:2]),
            np.array(a[2]),
            np.array(a[3]),
            np.array(a[4]),
            np.array(b[:2]),
            np.array(b[2]),
            np.array(b[3]),
            np.array(b[4]),
        )
    )


@pytest.mark.parametrize(
    ("a", "b", "expected"),
    [
        ((0, 0, 0, 4, 2), (3.9, 0, 0, 4, 2), True),
        ((0, 0, 0, 4, 2), (4.0, 0, 0, 4, 2), False),  # touching edges: zero area
        ((0, 0, 0, 4, 2), (0, 2.0, 0, 4, 2), False),
        ((0, 0, 0, 4, 2), (0, 1.99, 0, 4, 2), True),
        ((0, 0, 0, 4, 2), (0, 2.5, np.pi / 2, 4, 2), True),  # rotated box reaches down to y=0.5
        ((0, 0, 0, 4, 2), (0, 3.0, np.pi / 2, 4, 2), False),  # corner touches at y=1
        # Diamond next to a square: corner-to-edge separation along the diagonal.
        ((0, 0, 0, 2, 2), (1 + np.sqrt(2) + 1e-6, 0, np.pi / 4, 2, 2), False),
        ((0, 0, 0, 2, 2), (1 + np.sqrt(2) - 1e-3, 0, np.pi / 4, 2, 2), True),
        ((0, 0, 0, 0, 0), (0, 0, 0, 4, 2), False),  # zero-size box has no area
        ((0, 0, 0, 4, 0), (0, 0, 0, 4, 2), False),
        ((0, 0, 0, -1, -1), (0.9, 0, 0, 1, 1), True),  # -1 fill values: a 1 m x 1 m box
        ((0, 0, 0, 10, 0.5), (0, 0, np.pi / 2, 10, 0.5), True),  # crossing, no corner inside
    ],
)
def test_boxes_overlap_cases(a: tuple[float, ...], b: tuple[float, ...], expected: bool) -> None:
    assert _one(a, b) is expected
    assert _one(b, a) is expected


def _corners(
    x: float, y: float, h: float, length: float, width: float
) -> list[tuple[float, float]]:
    c, s = np.cos(h), np.sin(h)
    pts = [
        (length / 2, width / 2),
        (-length / 2, width / 2),
        (-length / 2, -width / 2),
        (length / 2, -width / 2),
    ]
    return [(x + c * u - s * v, y + s * u + c * v) for u, v in pts]


def _clip_area(subject: list[tuple[float, float]], clip: list[tuple[float, float]]) -> float:
    """Intersection area of two convex CCW polygons (Sutherland-Hodgman), an independent oracle."""
    out = subject
    for i in range(len(clip)):
        (ax, ay), (bx, by) = clip[i], clip[(i + 1) % len(clip)]

        def inside(p: tuple[float, float], ax=ax, ay=ay, bx=bx, by=by) -> bool:  # type: ignore[no-untyped-def]
            return (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) >= 0

        src, out = out, []
        for j in range(len(src)):
            p, q = src[j], src[(j + 1) % len(src)]
            if inside(q):
                if not inside(p):
                    out.append(_cross_point(p, q, (ax, ay), (bx, by)))
                out.append(q)
            elif inside(p):
                out.append(_cross_point(p, q, (ax, ay), (bx, by)))
        if not out:
            return 0.0
    xs, ys = np.array(out).T
    return 0.5 * abs(np.dot(xs, np.roll(ys, -1)) - np.dot(ys, np.roll(xs, -1)))


def _cross_point(p, q, a, b):  # type: ignore[no-untyped-def]
    dx1, dy1 = q[0] - p[0], q[1] - p[1]
    dx2, dy2 = b[0] - a[0], b[1] - a[1]
    t = ((a[0] - p[0]) * dy2 - (a[1] - p[1]) * dx2) / (dx1 * dy2 - dy1 * dx2)
    return (p[0] + t * dx1, p[1] + t * dy1)


def test_boxes_overlap_equals_polygon_clipping_on_random_boxes() -> None:
    rng = np.random.default_rng(0)
    n = 400
    a = np.column_stack(
        [rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n), rng.uniform(0.5, 6, (n, 2))]
    )
    b = np.column_stack(
        [rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n), rng.uniform(0.5, 6, (n, 2))]
    )
    got = boxes_overlap(a[:, :2], a[:, 2], a[:, 3], a[:, 4], b[:, :2], b[:, 2], b[:, 3], b[:, 4])
    areas = np.array([_clip_area(_corners(*ai), _corners(*bi)) for ai, bi in zip(a, b)])
    decided = (areas > 1e-6) | (areas == 0)  # skip numerically razor-thin intersections
    assert decided.mean() > 0.95
    np.testing.assert_array_equal(got[decided], areas[decided] > 0)
    assert 0.2 < got.mean() < 0.8  # the sample holds both outcomes


def test_box_headings_first_last_and_circular_mean() -> None:
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0], [0.0, 1.0]])
    h = trajectory_box_headings(xy)
    # segments: 0, pi/2, 0 (zero vector), pi
    np.testing.assert_allclose(h, [0.0, np.pi / 4, np.pi / 4, np.pi / 2, np.pi], atol=1e-12)


def test_box_headings_straddling_pi_use_the_circular_mean() -> None:
    a, b = np.pi - 0.1, -np.pi + 0.1
    xy = np.cumsum([[0, 0], [np.cos(a), np.sin(a)], [np.cos(b), np.sin(b)]], axis=0)
    h = trajectory_box_headings(xy)
    assert abs(abs(h[1]) - np.pi) < 1e-9  # the arithmetic mean would give 0
