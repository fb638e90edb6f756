"""scripts/target_neighbours.py: the targets' distances, on a scene of four hand-placed tracks."""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from golfer_testing.modules import load_script

from golfer.constants import ObjectType
from golfer.io import TFRecordWriter, read_scenarios, scenario_to_bytes
from golfer.scenario import Scenario


def _script() -> ModuleType:
    return load_script("scripts/target_neighbours.py", "target_neighbours")


def _four_tracks(scenario: Scenario) -> tuple[Scenario, list[int]]:
    """``scenario`` with only the self-driving car at (0, 0) and three vehicles valid at the
    current step: A at (3, 4) driving 5 m/s, B at (3, 10) standing, C at (30, 0) driving 10
    m/s; A and C are the targets. Returns the scenario and [sdc, A, B, C]."""
    t, c, sdc = scenario.tracks, scenario.current_time_index, scenario.sdc_track_index
    rows = [sdc, *[i for i in range(t.num_tracks) if i != sdc][:3]]
    valid, x, y = t.valid.copy(), t.x.copy(), t.y.copy()
    vx, vy, kind = t.velocity_x.copy(), t.velocity_y.copy(), t.object_types.copy()
    valid[:, c] = False
    valid[rows, c] = True
    x[rows, c], y[rows, c] = [0.0, 3.0, 3.0, 30.0], [0.0, 4.0, 10.0, 0.0]
    vx[rows, c], vy[rows, c] = [0.0, 3.0, 0.0, 10.0], [0.0, 4.0, 0.0, 0.0]
    kind[rows] = ObjectType.VEHICLE
    tracks = dataclasses.replace(
        t, valid=valid, x=x, y=y, velocity_x=vx, velocity_y=vy, object_types=kind
    )
    targets = np.array([rows[1], rows[3]], np.int64)
    out = dataclasses.replace(
        scenario,
        tracks=tracks,
        tracks_to_predict=targets,
        tracks_to_predict_difficulty=np.zeros(2, np.int8),
    )
    return out, rows


def test_current_rows_hold_each_tracks_distances(one_scenario_path: Path) -> None:
    scenario, rows = _four_tracks(next(iter(read_scenarios([str(one_scenario_path)]))))
    got = _script().current_rows(scenario)
    order = np.argsort(rows)  # current_rows lists the valid tracks in track order
    np.testing.assert_allclose(got["sdc_m"], np.array([0.0, 5.0, np.hypot(3, 10), 30.0])[order])
    # nearest neighbours: sdc-A 5, A-sdc 5, B-A 6, C-A hypot(27, 4)
    expected_nn = np.array([5.0, 5.0, 6.0, np.hypot(27.0, 4.0)])[order]
    np.testing.assert_allclose(got["nn_m"], expected_nn)
    np.testing.assert_allclose(got["speed_mps"], np.array([0.0, 5.0, 0.0, 10.0])[order])
    assert got["target"].tolist() == np.array([False, True, False, True])[order].tolist()


def test_measure_summarises_a_file(one_scenario_path: Path, tmp_path: Path) -> None:
    scenario, _ = _four_tracks(next(iter(read_scenarios([str(one_scenario_path)]))))
    path = tmp_path / "one.tfrecord"
    with TFRecordWriter(path) as writer:
        writer.write(scenario_to_bytes(scenario))
    out = _script().measure([str(path)], limit=5)
    assert out["scenarios"] == 1
    assert out["targets"]["count"] == 2
    assert out["targets_by_type"]["vehicle"]["count"] == 2
    assert out["targets_by_type"]["pedestrian"] == {"count": 0, "sdc_m": None, "nn_m": None}
    bands = {b["band_mps"]: (b["share"], b["count"]) for b in out["targets_by_speed"]}
    assert bands == {"0-0.5": (0.0, 0), "0.5-3": (0.0, 0), "3-8": (0.5, 1), "8+": (0.5, 1)}
    fast = next(b for b in out["targets_by_speed"] if b["band_mps"] == "8+")
    assert fast["sdc_m"] == [30.0] * 5 and fast["nn_m"] == [round(float(np.hypot(27, 4)), 2)] * 5
    assert out["all_tracks_by_type"]["vehicle"]["count"] == 4
    json.dumps(out, allow_nan=False)  # printable as strict JSON


def test_a_missing_file_is_a_one_line_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "none.tfrecord"
    monkeypatch.setattr(sys, "argv", ["target_neighbours.py", str(missing)])
    with pytest.raises(SystemExit) as exit_info:
        _script().main()
    assert exit_info.value.code == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("target_neighbours: ") and str(missing) in err and "\n" not in err
