"""The training loop through the real CLI: resume, Ctrl-C, NaN, bad input, overfitting."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import torch

from golfer.cli.main import main
from golfer.data import Sample
from golfer.train import read_checkpoint, train
from golfer.train import trainer as trainer_module

from .conftest import tiny_experiment, write_config

REPO = Path(__file__).resolve().parents[2]


def _cli(*args: object) -> int:
    return main(["train", "--device", "cpu", "--no-progress", *map(str, args)])


def _records(run: Path, split: str) -> list[dict[str, Any]]:
    lines = (run / "metrics.jsonl").read_text().splitlines()
    return [r for r in map(json.loads, lines) if r["split"] == split]


def test_resume_continues_exactly(tmp_path: Path, train_cache: Path) -> None:
    config = tiny_experiment(f"train.train_cache={train_cache}", num_workers=1, max_steps=5)
    path = write_config(tmp_path / "tiny.yaml", config)
    assert _cli("--config", path, "--out", tmp_path / "a") == 0
    # "killed" after step 2 (mid-epoch: 13 batches per epoch), then resumed
    assert _cli("--config", path, "--out", tmp_path / "b", "--stop-after-step", 2) == 0
    assert read_checkpoint(tmp_path / "b" / "checkpoints" / "last.pt")["step"] == 2
    stopped = json.loads((tmp_path / "b" / "summary.json").read_text())
    # A planned stop is not an interruption (issue 15, point 7).
    assert stopped["stop_reason"] == "stop_after_step" and stopped["interrupted"] is False
    assert stopped["step"] == 2 < stopped["total_steps"]
    assert _cli("--resume", tmp_path / "b") == 0
    a = read_checkpoint(tmp_path / "a" / "checkpoints" / "last.pt")
    b = read_checkpoint(tmp_path / "b" / "checkpoints" / "last.pt")
    assert a["step"] == b["step"] == 5
    assert a["model"].keys() == b["model"].keys()
    for key, value in a["model"].items():
        assert torch.equal(value, b["model"][key]), key
    for sa, sb in zip(a["optimizer"]["state"].values(), b["optimizer"]["state"].values()):
        assert torch.equal(sa["exp_avg_sq"], sb["exp_avg_sq"])
    assert [r["loss"] for r in _records(tmp_path / "a", "train")] == [
        r["loss"] for r in _records(tmp_path / "b", "train")
    ]
    assert (tmp_path / "b" / "config.yaml").is_file()
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert summary["step"] == 5 and summary["stop_reason"] == "finished"
    assert summary["interrupted"] is False


def test_weight_average_is_the_ema_of_the_optimizer_weights_and_resumes_exactly(
    tmp_path: Path, train_cache: Path
) -> None:
    config = tiny_experiment(f"train.train_cache={train_cache}", max_steps=4, ema_decay=0.5)
    path = write_config(tmp_path / "tiny.yaml", config)
    run = tmp_path / "b"
    assert _cli("--config", path, "--out", run, "--stop-after-step", 1) == 0
    first = read_checkpoint(run / "checkpoints" / "last.pt")
    # The first update copies the weights; the optimizer's own weights are kept beside them.
    for key, value in first["model"].items():
        assert torch.equal(value, first["train_weights"][key]), key
    assert _cli("--resume", run, "--stop-after-step", 2) == 0
    second = read_checkpoint(run / "checkpoints" / "last.pt")
    changed = 0
    for key, value in second["model"].items():
        expected = 0.5 * first["model"][key] + 0.5 * second["train_weights"][key]
        torch.testing.assert_close(value, expected, rtol=0, atol=1e-6)
        changed += int(not torch.equal(second["train_weights"][key], first["train_weights"][key]))
    assert changed > 0
    # Two resumptions land on the weights of an uninterrupted run, average included.
    assert _cli("--resume", run) == 0
    assert _cli("--config", path, "--out", tmp_path / "a") == 0
    a = read_checkpoint(tmp_path / "a" / "checkpoints" / "last.pt")
    b = read_checkpoint(run / "checkpoints" / "last.pt")
    for name in ("model", "train_weights"):
        for key, value in a[name].items():
            assert torch.equal(value, b[name][key]), (name, key)
    assert any(not torch.equal(v, a["train_weights"][k]) for k, v in a["model"].items())
    # The average never feeds back: without it the run takes exactly the same steps.
    plain = write_config(
        tmp_path / "plain.yaml", tiny_experiment(f"train.train_cache={train_cache}", max_steps=4)
    )
    assert _cli("--config", plain, "--out", tmp_path / "plain") == 0
    c = read_checkpoint(tmp_path / "plain" / "checkpoints" / "last.pt")
    assert "train_weights" not in c
    for key, value in c["model"].items():
        assert torch.equal(value, a["train_weights"][key]), key


def test_mirror_prob_one_trains_on_the_mirror_image_of_every_batch(
    tmp_path: Path, train_cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[torch.Tensor] = []
    real_step = trainer_module.step

    def recording_step(model: Any, batch: Any, **kwargs: Any) -> Any:
        seen.append(batch.target_future_xy.clone())
        return real_step(model, batch, **kwargs)

    monkeypatch.setattr(trainer_module, "step", recording_step, raising=True)
    futures = {}
    for prob in (0.0, 1.0):
        seen.clear()
        config = tiny_experiment(f"train.train_cache={train_cache}", max_steps=2, mirror_prob=prob)
        train(config, tmp_path / f"run-{prob}", device="cpu", progress=False)
        futures[prob] = [x.clone() for x in seen]
    assert len(futures[1.0]) == len(futures[0.0]) == 2
    for plain, mirrored in zip(futures[0.0], futures[1.0]):
        torch.testing.assert_close(mirrored[..., 0], plain[..., 0], rtol=0, atol=0)
        torch.testing.assert_close(mirrored[..., 1], -plain[..., 1], rtol=0, atol=0)
        assert plain[..., 1].abs().sum() > 0


def test_an_existing_run_is_never_overwritten(
    tmp_path: Path, train_cache: Path, capsys: Any
) -> None:
    path = write_config(
        tmp_path / "t.yaml",
        tiny_experiment(f"train.train_cache={train_cache}", max_steps=1, warmup_steps=0),
    )
    assert _cli("--config", path, "--out", tmp_path / "r") == 0
    assert _cli("--config", path, "--out", tmp_path / "r") == 2
    assert "--resume" in capsys.readouterr().err


def test_sigint_writes_a_checkpoint_then_exits(tmp_path: Path, train_cache: Path) -> None:
    config = tiny_experiment(
        f"train.train_cache={train_cache}",
        max_steps=100_000,
        checkpoint_every=100_000,
        num_workers=1,
    )
    path = write_config(tmp_path / "t.yaml", config)
    run = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    cmd = [
        sys.executable,
        "-m",
        "golfer",
        "train",
        "--config",
        path,
        "--out",
        run,
        "--device",
        "cpu",
    ]
    proc = subprocess.Popen(list(map(str, cmd)), env=env, stderr=subprocess.PIPE, text=True)
    # Generous: on a loaded 2-core machine the process alone can take a minute to start.
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if (run / "metrics.jsonl").is_file() and len(_records(run, "train")) >= 3:
            break
        time.sleep(0.1)
    logged = (run / "metrics.jsonl").is_file() and len(_records(run, "train")) >= 3
    assert logged, "training did not log 3 steps in time"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    state = read_checkpoint(run / "checkpoints" / "last.pt")
    assert state["step"] == _records(run, "train")[-1]["step"] >= 3
    assert "--resume" in err


def test_nan_loss_stops_naming_step_and_batch(
    tmp_path: Path, train_samples: list[Sample], monkeypatch: pytest.MonkeyPatch
) -> None:
    real_step = trainer_module.step
    calls = {"n": 0}

    def poisoned(*args: Any, **kwargs: Any) -> Any:
        result = real_step(*args, **kwargs)
        calls["n"] += 1
        if calls["n"] == 5:
            result.loss.total.data.fill_(float("nan"))
        return result

    monkeypatch.setattr(trainer_module, "step", poisoned)
    with pytest.raises(trainer_module.TrainingDivergedError) as info:
        train(tiny_experiment(max_steps=10), tmp_path / "r", dataset=train_samples, progress=False)
    message = str(info.value)
    assert "at step 5" in message and "scenarios" in message and "637f20cafde22ff8" in message
    assert "step 3" in message  # the last good checkpoint, which is kept
    assert read_checkpoint(tmp_path / "r" / "checkpoints" / "last.pt")["step"] == 3


def test_bad_input_is_a_clear_error(tmp_path: Path, train_cache: Path, capsys: Any) -> None:
    def fails(match: str, *args: object) -> None:
        capsys.readouterr()
        assert _cli(*args) == 2
        err = capsys.readouterr().err
        assert match in err, err

    base = tiny_experiment(f"train.train_cache={train_cache}", max_steps=2)
    good = write_config(tmp_path / "good.yaml", base)
    fails(
        "no cache there",
        "--config",
        good,
        "train.train_cache=/no/such/cache",
        "--out",
        tmp_path / "x",
    )
    fails(
        "train.train_cache is not set",
        "--config",
        good,
        "train.train_cache=",
        "--out",
        tmp_path / "x",
    )
    fails("max_agents", "--config", good, "features.max_agents=9", "--out", tmp_path / "x")
    from golfer.data import CacheMeta
    from golfer.data.cache import open_cache_for_writing

    empty = tmp_path / "empty_cache"
    open_cache_for_writing(empty, CacheMeta(base.features, all_agents=True, split="training"))
    fails("no samples", "--config", good, f"train.train_cache={empty}", "--out", tmp_path / "x")
    fails(
        "train.val_data", "--config", good, "train.val_data=/no/*.tfrecord", "--out", tmp_path / "x"
    )
    fails(
        "with overrides train.lrr=1: unknown config key train.lrr",
        "--config",
        good,
        "train.lrr=1",
        "--out",
        tmp_path / "x",
    )
    fails("to resume", "--resume", tmp_path / "x")

    assert _cli("--config", good, "--out", tmp_path / "run") == 0
    fails("model.hidden_dim", "--resume", tmp_path / "run", "model.hidden_dim=8")
    last = tmp_path / "run" / "checkpoints" / "last.pt"
    last.write_bytes(last.read_bytes()[:1000])
    fails("cannot read checkpoint", "--resume", tmp_path / "run")


def test_tiny_model_overfits_a_handful_of_samples(
    tmp_path: Path, train_samples: list[Sample]
) -> None:
    few = train_samples[:8]
    config = tiny_experiment(
        "model.goal_enabled=false",
        max_steps=30,
        lr=1e-2,
        warmup_steps=5,
        checkpoint_every=1000,
        log_every=1,
        grad_clip_norm=5.0,
    )
    summary = train(config, tmp_path / "r", dataset=few, progress=False, device="cpu")
    losses = [r["loss"] for r in _records(tmp_path / "r", "train")]
    first, last = sum(losses[:5]) / 5, sum(losses[-5:]) / 5
    assert summary.step == 30
    assert last < 0.1 * first, (first, last)


def test_run_directory_has_a_text_log_curves_and_pictures(
    tmp_path: Path, train_samples: list[Sample], val_glob: str
) -> None:
    # issue 15, point 10: TensorBoard held scalars only and there was no text log.
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    config = tiny_experiment(
        f"train.val_data={val_glob}", max_steps=4, validate_every=2, log_every=2
    )
    run = tmp_path / "r"
    summary = train(config, run, dataset=train_samples, progress=False, device="cpu")
    assert summary.best_checkpoint is not None and summary.best_checkpoint.is_file()
    text = (run / "train.log").read_text()
    assert "training on cpu x1" in text and f"validation: {val_glob}" in text
    assert re.search(r"step 2/4 epoch 0 loss \d+\.\d+ lr \S+ grad_norm \d+\.\d+", text)
    assert text.count(" validation: soft_map ") == 2  # steps 2 and 4
    assert "wrote " in text and "stopped (finished) at step 4 of 4" in text
    events = EventAccumulator(str(run / "tb"), size_guidance={"images": 0}).Reload()
    scalars = set(events.Tags()["scalars"])
    assert {"train/lr", "train/grad_norm", "train/loss", "val/soft_map", "val/min_ade"} <= scalars
    assert [e.step for e in events.Scalars("val/soft_map")] == [2, 4]
    images = events.Tags()["images"]
    assert sorted(images) == ["val/prediction_0", "val/prediction_1"]
    first = events.Images("val/prediction_0")[0]
    assert first.step == 2 and first.width > 100 and first.height > 100


def test_a_diverged_run_says_so_in_its_text_log(
    tmp_path: Path, train_samples: list[Sample], monkeypatch: pytest.MonkeyPatch
) -> None:
    real_step = trainer_module.step

    def poisoned(*args: Any, **kwargs: Any) -> Any:
        result = real_step(*args, **kwargs)
        result.loss.total.data.fill_(float("inf"))
        return result

    monkeypatch.setattr(trainer_module, "step", poisoned)
    with pytest.raises(trainer_module.TrainingDivergedError):
        train(tiny_experiment(max_steps=3), tmp_path / "r", dataset=train_samples, progress=False)
    assert "ERROR loss is inf at step 1" in (tmp_path / "r" / "train.log").read_text()


# --- issue 17: points 3, 4 and 13 ---------------------------------------------------------


def test_a_failing_end_validation_keeps_the_steps(
    tmp_path: Path, train_samples: list[Sample], womd_dir: Path
) -> None:
    # Point 3: the end-of-run validation ran before the last checkpoint; bad validation data
    # lost every step since the last one (here: all 4), with a traceback for NaN ground truth.
    import dataclasses

    from golfer.errors import GolferError
    from golfer.io import read_scenarios, write_scenarios

    scenario = next(iter(read_scenarios(womd_dir / "motion_data_one_scenario.tfrecord")))
    x = scenario.tracks.x.copy()
    x[scenario.tracks_to_predict[0], 50] = float("nan")  # a NaN future state, valid
    bad = dataclasses.replace(scenario, tracks=dataclasses.replace(scenario.tracks, x=x))
    write_scenarios(tmp_path / "val.tfrecord", [scenario, bad])
    config = tiny_experiment(
        f"train.val_data={tmp_path / 'val.tfrecord'}", max_steps=4, checkpoint_every=1000
    )
    with pytest.raises(GolferError, match=r"val.tfrecord, record 1: scenario .*: invalid: track"):
        train(config, tmp_path / "r", dataset=train_samples, progress=False)
    assert read_checkpoint(tmp_path / "r" / "checkpoints" / "last.pt")["step"] == 4


def test_a_folder_that_is_not_a_run_is_refused(tmp_path: Path, train_samples: list[Sample]) -> None:
    # Point 4: train --out into the user's folder overwrote config.yaml and summary.json.
    from golfer.errors import ConfigError

    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "config.yaml").write_text("my: own settings\n")
    (mine / "summary.json").write_text("{}")
    with pytest.raises(ConfigError, match="not a golfer"):
        train(tiny_experiment(max_steps=3), mine, dataset=train_samples, progress=False)
    (mine / "config.yaml").unlink()
    (mine / "notes.txt").write_text("x")
    with pytest.raises(ConfigError, match=r"not empty and not a golfer run \(it holds notes.txt"):
        train(tiny_experiment(max_steps=3), mine, dataset=train_samples, progress=False)
    assert (mine / "summary.json").read_text() == "{}"
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt", "summary.json"]
    # A run killed before its first checkpoint may start again in its own folder.
    run = tmp_path / "run"
    train(tiny_experiment(max_steps=3), run, dataset=train_samples, progress=False)
    (run / "checkpoints" / "last.pt").unlink()
    train(tiny_experiment(max_steps=3), run, dataset=train_samples, progress=False)
    assert [r["step"] for r in _records(run, "train")] == [1, 2, 3]


def test_resume_logs_each_step_once_and_summaries_are_strict_json(
    tmp_path: Path, train_samples: list[Sample]
) -> None:
    # Point 13: steps after the last checkpoint were logged twice after a resume; a resume of
    # a finished run wrote "final_loss": NaN (and grad_norm NaN without clipping).
    config = tiny_experiment(max_steps=6, checkpoint_every=4, grad_clip_norm=0.0)
    run = tmp_path / "r"
    train(config, run, dataset=train_samples, progress=False, stop_after_step=6)
    # as if killed after step 6 but before its checkpoint: last.pt is the one of step 4
    state = read_checkpoint(run / "checkpoints" / "last.pt")
    assert state["step"] == 6
    four = tmp_path / "four"
    train(config, four, dataset=train_samples, progress=False, stop_after_step=4)
    (run / "checkpoints" / "last.pt").write_bytes((four / "checkpoints" / "last.pt").read_bytes())
    train(config, run, dataset=train_samples, progress=False, resume=True)
    assert [r["step"] for r in _records(run, "train")] == [1, 2, 3, 4, 5, 6]
    summary = train(config, run, dataset=train_samples, progress=False, resume=True)
    assert summary.step == 6
    strict = json.loads(
        (run / "summary.json").read_text(),
        parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"),
    )
    assert isinstance(strict["final_loss"], float)
    for line in (run / "metrics.jsonl").read_text().splitlines():
        json.loads(line, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
