"""SUMO's flow figures (bench/sim_flow.py) on hand-made recordings, and its quick run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

import sim_flow

from golfer.constants import SignalState
from golfer.sim.engine import Recording
from golfer.sim.traffic import KIND_INDEX

REPO = Path(__file__).resolve().parents[2]


def _recording(rows: list[list[tuple[int, float, float, float]]], kinds: list[str]) -> Recording:
    """One step per list of (object, x, heading, speed) rows, every object on y = 0."""
    flat = [r for step in rows for r in step]
    n = len(flat)
    return Recording(
        step_offsets=np.cumsum([0] + [len(step) for step in rows]).astype(np.int64),
        obj=np.array([r[0] for r in flat], dtype=np.int64),
        x=np.array([r[1] for r in flat]),
        y=np.zeros(n),
        heading=np.array([r[2] for r in flat], dtype=np.float32),
        speed=np.array([r[3] for r in flat], dtype=np.float32),
        lane=np.full(n, -1, dtype=np.int64),
        edge=np.full(n, -1, dtype=np.int64),
        kind=np.array([KIND_INDEX[k] for k in kinds], dtype=np.int64),
        signals=np.full((len(rows), 0), SignalState.UNKNOWN, dtype=np.int8),
    )


def test_a_queue_moving_up_crawls_and_a_free_car_does_not() -> None:
    # Car 0 stands at x = 10; car 1 creeps up behind it (5 m back, facing it); car 2 drives
    # free at 12 m/s far away; a pedestrian (3) beside car 1 is no vehicle. Car 1 leaves
    # after the first step, car 2 enters at the second.
    rows = [
        [(0, 10.0, 0.0, 0.0), (1, 5.0, 0.0, 2.0), (3, 5.0, 0.0, 1.0)],
        [(0, 10.0, 0.0, 0.0), (2, 200.0, 0.0, 12.0), (3, 5.0, 0.0, 1.0)],
    ]
    flow = sim_flow.measure(_recording(rows, ["car", "car", "car", "ped"]))
    assert (flow.vehicles_first, flow.vehicles_last) == (2, 2)
    assert (flow.trips_begun, flow.trips_ended) == (1, 1)  # car 2 began, car 1 ended
    assert flow.still_share == pytest.approx(2 / 4)
    assert flow.moving_median_mps == pytest.approx(7.0)  # of 2 and 12 m/s
    # Only step 0 is sampled (stride 5): car 1 crawls, the only moving vehicle there.
    assert flow.crawl_share == pytest.approx(1.0)


def test_a_leader_behind_or_beside_the_lane_is_no_leader() -> None:
    # Car 1 faces away from car 0 (heading pi): car 0 is behind it.
    rows = [[(0, 10.0, 0.0, 0.0), (1, 5.0, np.pi, 2.0)]]
    assert sim_flow.measure(_recording(rows, ["car", "car"])).crawl_share == 0.0


def test_the_summary_sums_counts_and_averages_shares() -> None:
    a = sim_flow.Flow(10, 20, 4, 2, 0.5, 4.0, 0.2)
    b = sim_flow.Flow(30, 30, 6, 6, 0.3, 8.0, 0.4)
    out = sim_flow.summary([a, b])
    assert out["fill_ratio"] == pytest.approx(50 / 40)
    assert out["trips_ended_per_begun"] == pytest.approx(8 / 10)
    assert out["still_share"] == pytest.approx(0.4)
    assert out["moving_median_mps"] == pytest.approx(6.0)


def test_quick_run_prints_one_json_line_with_both_scales() -> None:
    done = subprocess.run(
        [sys.executable, "bench/sim_flow.py", "--quick"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert set(result["by_scale"]) == {"x1", "x0.3"}
    for figures in result["by_scale"].values():
        assert figures["vehicles_first"] > 0 and 0.0 <= figures["still_share"] <= 1.0


def test_zero_workers_is_a_one_line_error() -> None:
    proc = subprocess.run(
        [sys.executable, str(REPO / "bench" / "sim_flow.py"), "--workers", "0"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "--workers and --networks must be at least 1" in proc.stderr.strip().splitlines()[-1]
