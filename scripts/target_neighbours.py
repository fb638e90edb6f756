"""Where a dataset's targets are: how far from the self-driving car and from their nearest neighbour.

``golfer stats`` measures the targets' nearest-neighbour distance (``target_nn_distance_m``: the
centre distance to the nearest other track valid at the current step); this splits it by the
target's type and its speed at the current step (0-0.5, 0.5-3, 3-8 m/s and faster), beside the
target's distance from the self-driving car, and gives the same nearest-neighbour distance for
every track valid at the current step by type (targets or not), so that a gap in the targets'
figure can be told apart from a gap in how close the scene's tracks lie.

    python scripts/target_neighbours.py ../shared/womd/womd_scenario_input.tfrecord \
        ../shared/womd/motion_data_one_scenario.tfrecord ../shared/womd/motion_data_one_example.tfrecord
    python scripts/target_neighbours.py 'DIR/training.tfrecord-*' --limit 1000

Prints one JSON object: counts, and quantiles (10, 25, 50, 75, 90%) in metres.
"""

from __future__ import annotations

import itertools

import numpy as np
from summary_cli import run

from golfer.constants import ObjectType
from golfer.io import read_scenarios
from golfer.scenario import Scenario

SPEED_BANDS_MPS = (0.5, 3.0, 8.0)
"""Upper edges of the targets' speed bands; the last band is everything faster."""
QUANTILES = (0.1, 0.25, 0.5, 0.75, 0.9)
TYPES = (ObjectType.VEHICLE, ObjectType.PEDESTRIAN, ObjectType.CYCLIST)


def current_rows(scenario: Scenario) -> dict[str, np.ndarray]:
    """Per track valid at the current step (n,): ``type``, ``nn_m`` (centre distance to the
    nearest other such track, inf when alone), ``sdc_m`` (to the self-driving car), ``speed_mps``
    and ``target`` (bool)."""
    t, c = scenario.tracks, scenario.current_time_index
    now = np.flatnonzero(t.valid[:, c])
    xy = np.stack([t.x[now, c], t.y[now, c]], axis=1).astype(np.float64)
    gap = np.hypot(*(xy[None, :, :] - xy[:, None, :]).transpose(2, 0, 1))
    np.fill_diagonal(gap, np.inf)
    sdc_xy = np.array([t.x[scenario.sdc_track_index, c], t.y[scenario.sdc_track_index, c]])
    return {
        "type": t.object_types[now].astype(np.int64),
        "nn_m": gap.min(axis=1, initial=np.inf),
        "sdc_m": np.hypot(*(xy - sdc_xy).T),
        "speed_mps": np.hypot(t.velocity_x[now, c], t.velocity_y[now, c]).astype(np.float64),
        "target": np.isin(now, scenario.tracks_to_predict),
    }


def _quantiles(values: np.ndarray) -> list[float] | None:
    values = values[np.isfinite(values)]
    return [round(float(q), 2) for q in np.quantile(values, QUANTILES)] if len(values) else None


def _group(rows: dict[str, np.ndarray], keep: np.ndarray) -> dict[str, object]:
    return {
        "count": int(keep.sum()),
        "sdc_m": _quantiles(rows["sdc_m"][keep]),
        "nn_m": _quantiles(rows["nn_m"][keep]),
    }


def _by_speed(rows: dict[str, np.ndarray], targets: np.ndarray) -> list[dict[str, object]]:
    edges = (0.0, *SPEED_BANDS_MPS, np.inf)
    out: list[dict[str, object]] = []
    for lo, hi in itertools.pairwise(edges):
        inside = targets & (rows["speed_mps"] >= lo) & (rows["speed_mps"] < hi)
        band = f"{lo:g}-{hi:g}" if np.isfinite(hi) else f"{lo:g}+"
        share = round(float(inside.sum()) / float(targets.sum()), 4) if targets.any() else None
        out.append({"band_mps": band, "share": share, **_group(rows, inside)})
    return out


def measure(paths: list[str], limit: int) -> dict[str, object]:
    """The summary of the first ``limit`` scenarios in ``paths``."""
    parts: list[dict[str, np.ndarray]] = []
    for scenario in read_scenarios(paths):
        if len(parts) == limit:
            break
        parts.append(current_rows(scenario))
    keys = ("type", "nn_m", "sdc_m", "speed_mps", "target")
    rows = {k: np.concatenate([p[k] for p in parts]) if parts else np.zeros(0) for k in keys}
    targets = rows["target"].astype(np.bool_)
    kind = rows["type"]
    return {
        "scenarios": len(parts),
        "targets": _group(rows, targets),
        "targets_by_type": {t.name.lower(): _group(rows, targets & (kind == t)) for t in TYPES},
        "targets_by_speed": _by_speed(rows, targets),
        "all_tracks_by_type": {t.name.lower(): _group(rows, kind == t) for t in TYPES},
    }


def main() -> None:
    run(__doc__ or "", "target_neighbours", measure)


if __name__ == "__main__":
    main()
