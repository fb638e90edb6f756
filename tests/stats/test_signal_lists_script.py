"""scripts/signal_lists.py: listed signal lanes per step and by distance, on hand-made signals."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from types import ModuleType

import numpy as np
from golfer_testing.modules import load_script

from golfer.constants import SignalState
from golfer.io import TFRecordWriter, read_scenarios, scenario_to_bytes
from golfer.scenario import Scenario, TrafficSignals


def _script() -> ModuleType:
    return load_script("scripts/signal_lists.py", "signal_lists")


def _with_signals(scenario: Scenario) -> Scenario:
    """``scenario`` whose current step lists two lanes, 10 m east (GO) and 50 m north
    (UNKNOWN) of the self-driving car, and whose other steps list none."""
    t, sdc, c = scenario.tracks, scenario.sdc_track_index, scenario.current_time_index
    assert t.valid[sdc, c]
    steps = t.valid.shape[1]
    car = np.array([t.x[sdc, c], t.y[sdc, c], 0.0])
    valid = np.zeros((steps, 2), np.bool_)
    valid[c] = True
    stops = np.zeros((steps, 2, 3))
    stops[c] = car + np.array([[10.0, 0.0, 0.0], [0.0, 50.0, 0.0]])
    states = np.zeros((steps, 2), np.int8)
    states[c] = [SignalState.GO, SignalState.UNKNOWN]
    lanes = np.where(valid, np.array([7, 8]), 0).astype(np.int64)
    signals = TrafficSignals(lane_ids=lanes, states=states, stop_points_xyz=stops, valid=valid)
    return dataclasses.replace(scenario, signals=signals)


def test_listed_lanes_are_measured_from_the_car_at_their_step(one_scenario_path: Path) -> None:
    scenario = _with_signals(next(iter(read_scenarios([str(one_scenario_path)]))))
    distance_m, unknown = _script().listed_lanes(scenario)
    np.testing.assert_allclose(distance_m, [10.0, 50.0], atol=1e-6)
    assert unknown.tolist() == [False, True]


def test_measure_summarises_a_file(one_scenario_path: Path, tmp_path: Path) -> None:
    scenario = _with_signals(next(iter(read_scenarios([str(one_scenario_path)]))))
    path = tmp_path / "one.tfrecord"
    with TFRecordWriter(path) as writer:
        writer.write(scenario_to_bytes(scenario))
    out = _script().measure([str(path)], limit=5)
    steps = scenario.tracks.valid.shape[1]
    assert out["scenarios"] == 1 and out["steps"] == steps
    assert out["steps_listing_none"] == round((steps - 1) / steps, 4)
    assert out["scenarios_listing_none"] == 0.0
    assert out["lanes_per_listing_step"] == 2.0
    bands = {b["band_m"]: (b["share"], b["unknown_share"]) for b in out["by_distance"]}
    assert bands == {
        "0-20": (0.5, 0.0),
        "20-40": (0.0, None),
        "40-60": (0.5, 1.0),
        "60-80": (0.0, None),
        "80+": (0.0, None),
    }
    json.dumps(out, allow_nan=False)  # printable as strict JSON
