"""Which signal lanes a dataset's steps list, and how far from the self-driving car they lie.

``golfer stats`` measures the listed lanes per step (``signal_lanes_per_step``); this splits that
count: the share of steps and of scenarios that list none, the mean over the steps that list
any, and the listed lane states by the distance of their stop point from the self-driving car
(0-20, 20-40, 40-60, 60-80 m and beyond), with the share of them that read ``UNKNOWN``.

    python scripts/signal_lists.py ../shared/womd/womd_scenario_input.tfrecord \
        ../shared/womd/motion_data_one_scenario.tfrecord ../shared/womd/motion_data_one_example.tfrecord
    python scripts/signal_lists.py 'DIR/training.tfrecord-*' --limit 1000

Prints one JSON object.
"""

from __future__ import annotations

import itertools

import numpy as np
from summary_cli import run

from golfer.constants import SignalState
from golfer.io import read_scenarios
from golfer.scenario import Scenario

BANDS_M = (20.0, 40.0, 60.0, 80.0)
"""Upper edges of the distance bands; the last band is everything beyond 80 m."""


def listed_lanes(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """(n,) distance from the self-driving car of every listed lane state of every step where
    the car is valid, and (n,) bool whether it reads ``UNKNOWN``."""
    s, t, sdc = scenario.signals, scenario.tracks, scenario.sdc_track_index
    steps = min(s.num_steps, t.valid.shape[1])
    rows, slots = np.nonzero(s.valid[:steps] & t.valid[sdc, :steps, None])
    stop_xy = s.stop_points_xyz[rows, slots, :2]
    car_xy = np.stack([t.x[sdc, rows], t.y[sdc, rows]], axis=1)
    distance_m = np.hypot(*(stop_xy - car_xy).T)
    return distance_m, s.states[rows, slots] == SignalState.UNKNOWN


def _share(part: float, whole: float) -> float | None:
    return round(part / whole, 4) if whole else None


def _bands(distance_m: np.ndarray, unknown: np.ndarray) -> list[dict[str, object]]:
    """Per distance band: its share of the listed states and the share of those unknown."""
    edges = (0.0, *BANDS_M, np.inf)
    out: list[dict[str, object]] = []
    for lo, hi in itertools.pairwise(edges):
        inside = (distance_m >= lo) & (distance_m < hi)
        out.append(
            {
                "band_m": f"{lo:.0f}-{hi:.0f}" if np.isfinite(hi) else f"{lo:.0f}+",
                "share": _share(float(inside.sum()), len(distance_m)),
                "unknown_share": _share(float(unknown[inside].sum()), float(inside.sum())),
            }
        )
    return out


def measure(paths: list[str], limit: int) -> dict[str, object]:
    """The summary of the first ``limit`` scenarios in ``paths``."""
    counts: list[np.ndarray] = []
    distances: list[np.ndarray] = []
    unknowns: list[np.ndarray] = []
    for scenario in read_scenarios(paths):
        if len(counts) == limit:
            break
        counts.append(scenario.signals.valid.sum(axis=1))
        distance_m, unknown = listed_lanes(scenario)
        distances.append(distance_m)
        unknowns.append(unknown)
    per_step = np.concatenate(counts) if counts else np.zeros(0, np.int64)
    lit = per_step[per_step > 0]
    return {
        "scenarios": len(counts),
        "steps": len(per_step),
        "steps_listing_none": _share(float((per_step == 0).sum()), len(per_step)),
        "scenarios_listing_none": _share(
            float(sum(c.max(initial=0) == 0 for c in counts)), len(counts)
        ),
        "lanes_per_listing_step": round(float(lit.mean()), 2) if len(lit) else None,
        "by_distance": _bands(
            np.concatenate(distances) if distances else np.zeros(0),
            np.concatenate(unknowns) if unknowns else np.zeros(0, np.bool_),
        ),
    }


def main() -> None:
    run(__doc__ or "", "signal_lists", measure)


if __name__ == "__main__":
    main()
