"""Parked cars along the kerb: static tracks on the parking lanes of a network.

Legend: P parked cars, V points of one lane's centre line. SUMO never moves them (no simulated
vehicle may use a parking lane), so they are drawn once per network and added to every window;
what moves around them is SUMO's traffic.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from golfer.sim.traffic import KIND_INDEX

SLOT_LENGTH_M = 6.5
"""Kerb length per parking space."""
END_CLEARANCE_M = 10.0
"""No parking this close to either end of a lane (junctions and crossings)."""
OCCUPANCY_RANGE = (0.5, 0.95)
"""Share of spaces taken, drawn per network."""


@dataclass(frozen=True, eq=False)
class ParkedCars:
    """Parked cars of one network.

    Attributes:
        x, y: (P,) float64 box centre, metres.
        heading: (P,) float32 radians, counterclockwise from +x (along the kerb).
        kind: (P,) int64 index into :data:`golfer.sim.traffic.ALL_KINDS`.
    """

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    kind: np.ndarray

    @property
    def num_cars(self) -> int:
        return int(self.x.shape[0])

    @classmethod
    def none(cls) -> ParkedCars:
        return cls(np.zeros(0), np.zeros(0), np.zeros(0, np.float32), np.zeros(0, np.int64))


def _slots(shape: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres (x, y) and headings of the parking spaces along one (V, 2) lane centre line."""
    seg = np.diff(shape, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    arc = np.concatenate([[0.0], np.cumsum(seg_len)])
    usable = arc[-1] - 2.0 * END_CLEARANCE_M
    n = int(usable // SLOT_LENGTH_M)
    if n <= 0:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    s = END_CLEARANCE_M + (usable - n * SLOT_LENGTH_M) / 2.0 + SLOT_LENGTH_M * (np.arange(n) + 0.5)
    index = np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(seg) - 1)
    t = (s - arc[index]) / np.where(seg_len[index] > 0, seg_len[index], 1.0)
    xy = shape[index] + seg[index] * t[:, None]
    return xy[:, 0], xy[:, 1], np.arctan2(seg[index, 1], seg[index, 0])


def park_cars(parking_lanes: Sequence[np.ndarray], rng: np.random.Generator) -> ParkedCars:
    """Fill a drawn share of the spaces of ``parking_lanes`` with slightly uneven parked cars."""
    if not parking_lanes:
        return ParkedCars.none()
    occupancy = rng.uniform(*OCCUPANCY_RANGE)
    parts = [_slots(shape) for shape in parking_lanes]
    x = np.concatenate([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    heading = np.concatenate([p[2] for p in parts])
    taken = rng.random(len(x)) < occupancy
    n = int(taken.sum())
    along = rng.uniform(-0.6, 0.6, n)
    across = rng.uniform(-0.25, 0.25, n)
    h = heading[taken]
    c, s = np.cos(h), np.sin(h)
    return ParkedCars(
        x=x[taken] + along * c - across * s,
        y=y[taken] + along * s + across * c,
        heading=(h + rng.normal(0.0, 0.03, n)).astype(np.float32),
        kind=np.full(n, KIND_INDEX["car"], dtype=np.int64),
    )
