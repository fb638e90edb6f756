"""scripts/map_extent.py: how far maps reach beyond the SDC's path box, on a hand-made map."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from golfer_testing.maps import unconnected_map
from golfer_testing.modules import load_script

from golfer.constants import MapFeatureKind
from golfer.io import TFRecordWriter, read_scenarios, scenario_to_bytes
from golfer.scenario import Scenario


def _script() -> ModuleType:
    return load_script("scripts/map_extent.py", "map_extent")


def _with_map(scenario: Scenario) -> tuple[Scenario, np.ndarray, np.ndarray]:
    """``scenario`` with a 10 m lane from the SDC path box's east edge eastward and a 4 m road
    edge northward from 3 m north of the box; the box's (lo, hi) corners."""
    t, sdc = scenario.tracks, scenario.sdc_track_index
    v = t.valid[sdc]
    path = np.stack([t.x[sdc][v], t.y[sdc][v]], axis=1).astype(np.float64)
    lo, hi = path.min(axis=0), path.max(axis=0)
    xs = hi[0] + np.arange(11.0)
    lane = np.stack([xs, np.full(11, lo[1]), np.zeros(11)], axis=1)
    edge = np.array([[lo[0], hi[1] + 3.0, 0.0], [lo[0], hi[1] + 7.0, 0.0]])
    m = unconnected_map(
        [0, 1], [MapFeatureKind.LANE, MapFeatureKind.ROAD_EDGE], [2, 1], [lane, edge]
    )
    return dataclasses.replace(scenario, map=m), lo, hi


def test_distances_beyond_the_path_box_and_line_lengths(one_scenario_path: Path) -> None:
    script = _script()
    scenario, _, _ = _with_map(next(iter(read_scenarios([str(one_scenario_path)]))))
    beyond = script.beyond_path_box_m(scenario)
    np.testing.assert_allclose(beyond[:11, 0], np.arange(11.0), atol=1e-9)
    np.testing.assert_allclose(beyond[:11, 1], 0.0, atol=1e-9)
    np.testing.assert_allclose(beyond[11:], [[0.0, 3.0], [0.0, 7.0]], atol=1e-9)
    lengths = script.line_lengths_m(scenario)
    np.testing.assert_allclose(lengths["lane"], [10.0])
    np.testing.assert_allclose(lengths["road_edge"], [4.0])
    assert len(lengths["road_line"]) == 0


def test_measure_summarises_a_file(one_scenario_path: Path, tmp_path: Path) -> None:
    script = _script()
    scenario, lo, hi = _with_map(next(iter(read_scenarios([str(one_scenario_path)]))))
    path = tmp_path / "one.tfrecord"
    with TFRecordWriter(path) as writer:
        writer.write(scenario_to_bytes(scenario))
    out = script.measure([str(path)], limit=5)
    assert out["scenarios"] == 1
    assert out["beyond_path_box_max_m"] == [10.0, 7.0]
    assert out["points"] == 13
    # Bounding box: x from the box's west edge to 10 m east of it, y from its south edge to 7 m
    # north of it.
    area = (hi[0] + 10.0 - lo[0]) * (hi[1] + 7.0 - lo[1]) / 1e6
    assert out["bounding_box_km2"] == pytest.approx(area, abs=1e-4)
    assert out["median_length_m"] == {"lane": 10.0, "road_line": None, "road_edge": 4.0}
    json.dumps(out, allow_nan=False)  # printable as strict JSON
