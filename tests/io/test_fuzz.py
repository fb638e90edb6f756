"""Fuzzing the reader (issue 17): every mutation ends as a typed error or valid scenarios.

``bench/fuzz.py`` holds the mutations; this test runs a few hundred of them (set
``GOLFER_FUZZ_CASES`` for more) and fails on any exception that is not a ``GolferError``, on an
accepted scenario that is invalid or gives non-finite features, and on a case that hangs.
"""

from __future__ import annotations

import os
from pathlib import Path
from types import ModuleType

import pytest
from golfer_testing.modules import load_script


def _fuzz_module() -> ModuleType:
    return load_script("bench/fuzz.py", "golfer_bench_fuzz")


def test_every_mutation_is_a_typed_error_or_a_valid_scenario(
    one_scenario_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    fuzz = _fuzz_module()
    cases = int(os.environ.get("GOLFER_FUZZ_CASES", "300"))
    seed = int(os.environ.get("GOLFER_FUZZ_SEED", "0"))
    caplog.set_level("ERROR")  # thousands of "skipping corrupt record" warnings otherwise
    report = fuzz.fuzz(fuzz.crop_seed(one_scenario_path), cases, seed=seed, timeout_s=20.0)
    summary = report.to_dict()
    assert summary["other_exceptions"] == 0 and summary["hangs"] == 0, summary["failures"]
    assert summary["cases"] == cases
    # Every kind of mutation ran, and both outcomes occur: the test exercises both paths.
    assert set(summary["by_kind"]) == set(fuzz.KINDS)
    assert summary["accepted"] > 0 and summary["typed_errors"] > 0


def test_known_findings_stay_fixed(one_scenario_path: Path, tmp_path: Path) -> None:
    """Mutations that main accepted before issue 17: an absurd coordinate, a repeated target."""
    from golfer.errors import RecordError
    from golfer.io import read_scenarios
    from golfer.io.protos import scenario_pb2
    from golfer.io.tfrecord import frame_record

    payload = _fuzz_module().crop_seed(one_scenario_path)
    msg = scenario_pb2.Scenario.FromString(payload)
    state = next(s for s in msg.tracks[0].states if s.valid)
    state.center_x = 1e308  # overflowed float32 in the features
    path = tmp_path / "big.tfrecord"
    path.write_bytes(frame_record(msg.SerializeToString()))
    with pytest.raises(
        RecordError, match=r"record 0: scenario .*: invalid: track 0 .*x is 1e\+308"
    ):
        list(read_scenarios(path))
    msg = scenario_pb2.Scenario.FromString(payload)
    msg.tracks_to_predict.add().CopyFrom(msg.tracks_to_predict[0])
    path.write_bytes(frame_record(msg.SerializeToString()))
    with pytest.raises(RecordError, match=r"tracks_to_predict names track .* twice"):
        list(read_scenarios(path))
