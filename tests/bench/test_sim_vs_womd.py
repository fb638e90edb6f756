"""The simulated-against-real report (bench/sim_vs_womd.py): its tables and saved-result replay."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

import sim_vs_womd

from golfer.stats import STATS, DatasetStats


def _result(distance: float) -> dict[str, Any]:
    stats = DatasetStats().to_json()
    return {
        "commit": "abc1234+dirty",
        "distances": {s.name: distance for s in STATS},
        "stats": {"womd": stats, "sim": stats},
    }


def test_the_table_has_a_column_per_baseline_and_ratios_to_the_first() -> None:
    after, before, middle = _result(1.0), _result(4.0), _result(2.0)
    table = sim_vs_womd._table(after, [("before", before), ("mid", middle)])
    lines = table.splitlines()
    assert lines[0] == "| statistic | distance | before | mid | after | after / before |"
    first = STATS[0]
    assert f"| `{first.name}` | W1 {first.unit} | 4 | 2 | 1 | 0.25 |" in lines


def test_the_headline_counts_the_distances_at_most_half_of_before() -> None:
    after, before = _result(1.0), _result(2.0)
    after["distances"][STATS[0].name] = 1.5
    headline = sim_vs_womd._headline(after, before)
    assert headline["statistics_compared"] == len(STATS)
    assert headline["statistics_at_most_half_of_before"] == len(STATS) - 1
    assert "stats" not in headline and "distances" not in headline


def test_a_baseline_is_labelled_by_its_commit_unless_named(tmp_path: Path) -> None:
    path = tmp_path / "before.json"
    path.write_text(json.dumps(_result(1.0)))
    assert sim_vs_womd._baseline(str(path))[0] == "abc1234"
    assert sim_vs_womd._baseline(f"old={path}")[0] == "old"


def test_from_result_replays_a_saved_result_without_measuring(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    saved = tmp_path / "result.json"
    saved.write_text(json.dumps(_result(1.0)))
    before = tmp_path / "before.json"
    before.write_text(json.dumps(_result(2.0)))
    argv = ["sim_vs_womd.py", "--from-result", str(saved), "--baseline", f"b={before}"]
    monkeypatch.setattr(sys, "argv", argv)
    sim_vs_womd.main()
    printed = capsys.readouterr().out.splitlines()
    assert printed[-1].startswith("{")
    assert json.loads(printed[-1])["statistics_at_most_half_of_before"] == len(STATS)
    assert any(line.startswith("| statistic | distance | b | after |") for line in printed)


def test_the_moving_speed_table_reads_the_speed_histograms() -> None:
    result = _result(1.0)
    entry = result["stats"]["sim"]["stats"]["speed_mps.vehicle"]
    counts = [0] * len(entry["counts"])
    counts[0], counts[3], counts[5] = 6, 3, 1  # 60% still; of the moving, 3 in bin 3, 1 in bin 5
    result["stats"]["sim"] = json.loads(json.dumps(result["stats"]["sim"]))
    result["stats"]["sim"]["stats"]["speed_mps.vehicle"]["counts"] = counts
    edges = entry["edges"]
    centre = lambda i: (edges[i] + edges[i + 1]) / 2  # noqa: E731
    row = sim_vs_womd._moving_table(result).splitlines()[2]
    assert row == (f"| vehicle | - | 60.0% | - | {centre(3):.2f} m/s | - | {centre(5):.2f} m/s |")


def test_the_chance_table_compares_each_distance_with_the_draws() -> None:
    after, before = _result(1.0), _result(4.0)
    first, second = STATS[0].name, STATS[1].name
    values: dict[str, list[float | None]] = {s.name: [0.5, 2.0] for s in STATS}
    values[first] = [3.0, 5.0]  # 1.0 is within chance; half of before (2.0) is under the median
    values[second] = [0.2, 0.4]  # 1.0 is beyond chance; 2.0 is over the median
    after["chance"] = {"sample_size": 2, "draws": 10, "quantiles": [0.5, 0.9], "values": values}
    lines = sim_vs_womd._chance_table(after, before).splitlines()
    assert lines[0].startswith("| statistic | after | chance p50 (2 scenes) | chance p90 |")
    assert f"| `{first}` | 1 | 3 | 5 | yes | no |" in lines
    assert f"| `{second}` | 1 | 0.2 | 0.4 | no | yes |" in lines
    assert sim_vs_womd._headline(after, before)["statistics_within_chance"] == len(STATS) - 1
    assert "rerun with --chance-draws" in sim_vs_womd._chance_table(_result(1.0), None)


def test_a_baseline_against_other_real_files_is_measured_again() -> None:
    after, before = _result(1.0), _result(2.0)
    assert sim_vs_womd._against(after, before) is before  # same real data: as saved
    other = DatasetStats()
    other.add_samples({"tracks_per_scenario": np.array([10.0])})
    before["stats"] = {"womd": other.to_json(), "sim": before["stats"]["sim"]}
    sim = DatasetStats()
    sim.add_samples({"tracks_per_scenario": np.array([30.0])})
    after["stats"] = {"womd": sim.to_json(), "sim": after["stats"]["sim"]}
    before["stats"]["sim"] = sim.to_json()
    again = sim_vs_womd._against(after, before)
    # The baseline's simulation (30 tracks) against the result's real data (also 30): distance 0.
    assert again["distances"]["tracks_per_scenario"] == 0.0
    assert again["distances_as_saved"]["tracks_per_scenario"] == 2.0
