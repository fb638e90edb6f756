"""How far a dataset's maps reach beyond the self-driving car's path, and how long their lines are.

WOMD cuts each scenario's map to a region round the self-driving car; a simulator that keeps
whole features reaches farther, and its points per km² (``golfer stats``) fall. For every
scenario: the box round the SDC's valid positions, each map point's distance beyond it along x
and along y (0 inside), the area of the map points' bounding box and their number; per kind, the
median polyline length.

    python scripts/map_extent.py ../shared/womd/womd_scenario_input.tfrecord,../shared/womd/motion_data_one_scenario.tfrecord
    python scripts/map_extent.py 'DIR/training.tfrecord-*' --limit 200

Prints one JSON object (means over scenarios unless named otherwise).
"""

from __future__ import annotations

import argparse
import glob
import json

import numpy as np

from golfer.constants import MapFeatureKind
from golfer.io import read_scenarios
from golfer.scenario import Scenario


def beyond_path_box_m(scenario: Scenario) -> np.ndarray:
    """(N, 2) distance of every map point beyond the box round the SDC's valid positions, along
    x and y (0 inside)."""
    t, sdc = scenario.tracks, scenario.sdc_track_index
    valid = t.valid[sdc]
    path = np.stack([t.x[sdc][valid], t.y[sdc][valid]], axis=1).astype(np.float64)
    pts = scenario.map.points_xyz.values[:, :2]
    return np.maximum(np.maximum(path.min(axis=0) - pts, pts - path.max(axis=0)), 0.0)


def line_lengths_m(scenario: Scenario) -> dict[str, np.ndarray]:
    """Polyline length of every lane, road line and road edge, by kind name."""
    m = scenario.map
    out = {}
    for kind in (MapFeatureKind.LANE, MapFeatureKind.ROAD_LINE, MapFeatureKind.ROAD_EDGE):
        rows = [m.points_xyz[int(f)][:, :2] for f in np.flatnonzero(m.kinds == kind)]
        out[kind.name.lower()] = np.array(
            [np.hypot(*np.diff(r, axis=0).T).sum() for r in rows if len(r) > 1]
        )
    return out


def _median(values: np.ndarray) -> float | None:
    return round(float(np.median(values)), 1) if len(values) else None


def measure(paths: list[str], limit: int) -> dict[str, object]:
    """The summary of the first ``limit`` scenarios with a map in ``paths``."""
    beyond: list[np.ndarray] = []
    areas: list[float] = []
    counts: list[int] = []
    lengths: dict[str, list[np.ndarray]] = {}
    for scenario in read_scenarios(paths):
        if len(counts) == limit:
            break
        pts = scenario.map.points_xyz.values[:, :2]
        if len(pts) < 2:
            continue
        beyond.append(beyond_path_box_m(scenario))
        extent = pts.max(axis=0) - pts.min(axis=0)
        areas.append(float(extent[0] * extent[1]) / 1e6)
        counts.append(len(pts))
        for name, values in line_lengths_m(scenario).items():
            lengths.setdefault(name, []).append(values)
    far = np.concatenate(beyond) if beyond else np.zeros((0, 2))
    return {
        "scenarios": len(counts),
        "beyond_path_box_max_m": [round(float(v), 1) for v in far.max(axis=0, initial=0.0)],
        "beyond_path_box_p99_m": [
            round(float(v), 1) for v in (np.percentile(far, 99, axis=0) if len(far) else [0, 0])
        ],
        "bounding_box_km2": round(float(np.mean(areas)), 4) if areas else None,
        "points": round(float(np.mean(counts)), 1) if counts else None,
        "median_length_m": {name: _median(np.concatenate(v)) for name, v in lengths.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("data", help="files, directories or globs, joined by commas")
    parser.add_argument("--limit", type=int, default=1000, help="scenarios read at most")
    args = parser.parse_args()
    paths = sorted(p for part in args.data.split(",") for p in glob.glob(part))
    if not paths:
        parser.error(f"no file matches {args.data}")
    if args.limit < 1:
        parser.error("--limit must be at least 1")
    print(json.dumps(measure(paths, args.limit)))


if __name__ == "__main__":
    main()
