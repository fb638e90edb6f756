"""``golfer preprocess`` through the real command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from golfer.cli.main import main
from golfer.data import CacheDataset, FeatureConfig
from golfer.io import write_scenarios
from golfer.scenario import Scenario


def test_cli_writes_resumes_and_rejects_other_config(
    tmp_path: Path, scenario: Scenario, capsys: pytest.CaptureFixture[str]
) -> None:
    write_scenarios(tmp_path / "a.tfrecord", [scenario])
    out = tmp_path / "cache"
    args = [
        "preprocess",
        "--data",
        str(tmp_path / "*.tfrecord"),
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main([*args, "--json", "--set", "max_agents=8", "--workers", "1"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (summary["scenarios"], summary["samples"], summary["shards_written"]) == (1, 2, 1)
    assert len(CacheDataset(out, FeatureConfig(max_agents=8))) == 2
    assert main([*args, "--set", "max_agents=8"]) == 0
    assert "0 written, 1 already done" in capsys.readouterr().out
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "max_agents: 64 != 8" in err and "Traceback" not in err
    config = tmp_path / "exp.yaml"
    config.write_text("features:\n  max_agents: 8\n  bogus: 1\n")
    assert main([*args, "--config", str(config)]) == 2
    assert "bogus" in capsys.readouterr().err
    assert main(["preprocess", "--data", str(tmp_path / "none*"), "--out", str(out)]) == 2
    assert "no files match" in capsys.readouterr().err
