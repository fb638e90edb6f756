"""``golfer preprocess`` through the real command line."""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import pytest

from golfer.cli.main import main
from golfer.data import CacheDataset, FeatureConfig
from golfer.errors import GolferError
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


def test_config_takes_the_training_presets_and_train_says_how_to_rebuild(
    tmp_path: Path, scenario: Scenario, capsys: pytest.CaptureFixture[str]
) -> None:
    # issue 15, point 2: `--config demo` was "cannot read config"; a cache of the default
    # features was refused by `train --config demo` without saying how to rebuild it.
    from golfer.train import experiment_preset, load_experiment_config
    from golfer.train.data import open_train_dataset

    write_scenarios(tmp_path / "a.tfrecord", [scenario])
    data = str(tmp_path / "*.tfrecord")
    demo = experiment_preset("demo")
    common = ["--data", data, "--no-progress", "--workers", "1"]
    assert main(["preprocess", *common, "--out", str(tmp_path / "demo"), "--config", "demo"]) == 0
    assert CacheDataset(tmp_path / "demo").config == demo.features
    open_train_dataset(load_experiment_config("demo", [f"train.train_cache={tmp_path / 'demo'}"]))

    assert main(["preprocess", *common, "--out", str(tmp_path / "default")]) == 0
    capsys.readouterr()
    config = load_experiment_config("demo", [f"train.train_cache={tmp_path / 'default'}"])
    with pytest.raises(GolferError) as info:
        open_train_dataset(config)
    message = str(info.value)
    assert "max_agents: 16 != 64" in message
    # The command in the message, with its placeholders filled in, builds a cache train takes.
    command = message.split("`")[1]
    assert command.startswith("golfer preprocess --data 'TRAINING_FILES' --out NEW_CACHE --set")
    argv = shlex.split(command)[1:]
    argv[argv.index("TRAINING_FILES")] = data
    argv[argv.index("NEW_CACHE")] = str(tmp_path / "rebuilt")
    assert main([*argv, "--no-progress", "--workers", "1"]) == 0
    open_train_dataset(
        load_experiment_config("demo", [f"train.train_cache={tmp_path / 'rebuilt'}"])
    )
