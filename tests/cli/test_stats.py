"""``golfer stats`` on the real files: table, JSON, plots, two datasets side by side, errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from golfer.cli.main import main
from golfer.stats import STATS


def test_two_datasets_json_and_plots(
    one_scenario_path: Path,
    scenario_input_path: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    both = f"{one_scenario_path},{scenario_input_path}"
    argv = ["stats", both, str(one_scenario_path), "--labels", "womd,one", "--workers", "1"]
    assert main([*argv, "--json", "--no-progress", "--plots", str(tmp_path)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [d["label"] for d in doc["datasets"]] == ["womd", "one"]
    assert [d["scenarios"] for d in doc["datasets"]] == [2, 1]
    values = doc["distances"][0]["values"]
    assert set(values) == {s.name for s in STATS}
    # One scenario of two: its own tracks count (83) against the mean of 83 and 257.
    assert values["tracks_per_scenario"] == pytest.approx((257 - 83) / 2, abs=5.0)
    assert values["target_trajectory_type"] > 0.0
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == sorted(f"stats_{g}.png" for g in {s.group for s in STATS})
    assert all(p.stat().st_size < 200_000 for p in tmp_path.glob("*.png"))


def test_table_and_self_distance_zero(
    one_scenario_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = str(one_scenario_path)
    assert main(["stats", path, path, "--labels", "a,b", "--workers", "1", "--no-progress"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["statistic", "unit", "a", "b"]
    row = next(line for line in lines if line.startswith("tracks_per_scenario "))
    assert row.split()[-1] == "0"
    assert "Wasserstein-1" in lines[-1]


def test_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["stats", str(tmp_path / "missing.tfrecord"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("golfer stats: error:")
    assert main(["stats", "a", "b", "--labels", "x", "--no-progress"]) == 2
    assert "--labels" in capsys.readouterr().err


def test_chance_draws_samples_of_the_references_size(
    one_scenario_path: Path,
    scenario_input_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    one, both = str(one_scenario_path), f"{one_scenario_path},{scenario_input_path}"
    common = ["--labels", "ref,two", "--workers", "1", "--no-progress", "--chance", "8"]
    assert main(["stats", one, both, *common, "--json"]) == 0
    chance = json.loads(capsys.readouterr().out)["distances"][0]["chance"]
    assert chance["sample_size"] == 1 and chance["draws"] == 8
    # Each draw is one of the two scenes (83 or 257 tracks) against both: half the gap away.
    assert chance["p90"]["tracks_per_scenario"] == pytest.approx((257 - 83) / 2, abs=5.0)
    assert main(["stats", one, both, *common]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[-3:] == ["distance", "chance", "p90"]
    assert lines[-1].startswith("chance p90: 90th percentile of the distances from 8 random")
    # The reference cannot be larger than the dataset samples are drawn from.
    assert main(["stats", both, one, *common]) == 2
    assert "fewer than the reference's 2" in capsys.readouterr().err
