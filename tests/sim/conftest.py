"""Fixtures of the simulator tests: one small simulated dataset shared by the module tests."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from golfer.scenario import Scenario

HAVE_SUMO = all(importlib.util.find_spec(m) is not None for m in ("sumo", "libsumo"))
needs_sumo = pytest.mark.skipif(not HAVE_SUMO, reason="eclipse-sumo/libsumo not installed")


@pytest.fixture(scope="session")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> tuple[object, list[Scenario]]:
    """60 training scenarios of seed 1 (two networks): (summary, scenarios read back)."""
    if not HAVE_SUMO:
        pytest.skip("eclipse-sumo/libsumo not installed")
    from golfer.io import read_scenarios
    from golfer.sim import simulate

    out: Path = tmp_path_factory.mktemp("sim")
    summary = simulate(out, 60, seed=1, workers=1, progress=False)
    return summary, list(read_scenarios([str(p) for p in summary.paths]))
