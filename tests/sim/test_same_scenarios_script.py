from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from golfer_testing.modules import load_script

from golfer.io import TFRecordWriter, scenario_to_bytes
from golfer.scenario import Scenario
from golfer.sim import SimulationSummary
from golfer.sim.windows import STATIC_FIRST_ID


def _script() -> ModuleType:
    return load_script("scripts/same_scenarios.py", "same_scenarios")


def _old_ids(s: Scenario) -> Scenario:
    """``s`` with its static objects numbered after the simulated ones, as before
    ``STATIC_FIRST_ID``."""
    ids = s.tracks.ids.copy()
    static = ids >= STATIC_FIRST_ID
    ids[static] = ids[~static].max() + 1 + np.arange(static.sum())
    name = dict(zip(s.tracks.ids.tolist(), ids.tolist(), strict=True))
    interest = np.array([name[i] for i in s.objects_of_interest.tolist()], dtype=np.int64)
    return dataclasses.replace(
        s, tracks=dataclasses.replace(s.tracks, ids=ids), objects_of_interest=interest
    )


def _write(directory: Path, scenarios: list[Scenario]) -> None:
    directory.mkdir()
    with TFRecordWriter(directory / "training.tfrecord-00000-of-00001") as writer:
        for s in scenarios:
            writer.write(scenario_to_bytes(s))


def test_static_ids_are_the_one_difference_it_forgives(
    simulated: tuple[SimulationSummary, list[Scenario]],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    main = _script().main
    scenarios = simulated[1][:4]
    assert all((s.tracks.ids >= STATIC_FIRST_ID).any() for s in scenarios)  # parked cars
    old, new, moved = tmp_path / "old", tmp_path / "new", tmp_path / "moved"
    _write(old, [_old_ids(s) for s in scenarios])
    _write(new, scenarios)
    shifted = dataclasses.replace(scenarios[2].tracks, x=scenarios[2].tracks.x + 0.5)
    _write(moved, [*scenarios[:2], dataclasses.replace(scenarios[2], tracks=shifted), scenarios[3]])

    assert main([str(new), str(new)]) == 0  # byte-equal shards
    assert main([str(old), str(new)]) == 1  # the ids differ
    assert main([str(old), str(new), "--rename-static-ids"]) == 0
    capsys.readouterr()
    assert main([str(old), str(moved), "--rename-static-ids"]) == 1
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0] == f"training.tfrecord-00000-of-00001: {scenarios[2].scenario_id} differs"
    assert json.loads(out[-1]) == {"shards": 1, "scenarios": 4, "differing": 1}
    assert main([str(tmp_path / "none"), str(new)]) == 2
