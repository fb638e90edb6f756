"""The demo's pieces that need no pipeline run (the run itself is in test_smoke.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from golfer.cli.main import main
from golfer.errors import ConfigError
from golfer.pipeline.demo import FULL, QUICK, DemoConfig, _comparison_table, run_demo


def test_configs() -> None:
    assert QUICK.train_scenarios < FULL.train_scenarios and QUICK.train_steps < FULL.train_steps
    with pytest.raises(ConfigError, match="train_steps"):
        DemoConfig(train_steps=0)


def test_refuses_an_earlier_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "run").mkdir()
    with pytest.raises(ConfigError, match="earlier demo run"):
        run_demo(tmp_path, QUICK)
    assert main(["demo", "--quick", "--out", str(tmp_path)]) == 2
    assert "earlier demo run" in capsys.readouterr().err


def test_comparison_table() -> None:
    m = {
        "soft_map": 0.5,
        "map": 0.25,
        "min_ade": 1.0,
        "min_fde": 2.0,
        "miss_rate": 0.1,
        "overlap_rate": 0.0,
    }
    table = _comparison_table({"golfer": m, "constant_velocity": m})
    lines = table.splitlines()
    assert lines[0].startswith("| model | soft_map | map | min_ade")
    assert lines[2] == "| golfer | 0.5000 | 0.2500 | 1.0000 | 2.0000 | 0.1000 | 0.0000 |"
    assert len(lines) == 4
