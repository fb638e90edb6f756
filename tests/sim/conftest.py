"""Fixtures of the simulator tests: one small simulated dataset shared by the module tests."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from golfer.scenario import Scenario
from golfer.sim import SimulationSummary  # importing golfer.sim does not import SUMO

HAVE_SUMO = all(importlib.util.find_spec(m) is not None for m in ("sumo", "libsumo"))
needs_sumo = pytest.mark.skipif(not HAVE_SUMO, reason="eclipse-sumo/libsumo not installed")


@pytest.fixture(scope="session")
def simulated(tmp_path_factory: pytest.TempPathFactory) -> tuple[SimulationSummary, list[Scenario]]:
    """24 training scenarios of seed 1 from two networks: (summary, scenarios read back)."""
    if not HAVE_SUMO:
        pytest.skip("eclipse-sumo/libsumo not installed")
    from golfer.io import read_scenarios
    from golfer.sim import runner, simulate

    out: Path = tmp_path_factory.mktemp("sim")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(runner, "WINDOWS_PER_NETWORK", 12)
        summary = simulate(out, 24, seed=1, workers=1, progress=False)
    return summary, list(read_scenarios([str(p) for p in summary.paths]))
