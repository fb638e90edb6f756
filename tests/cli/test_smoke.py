"""End-to-end smoke test through the real CLI (``golfer.cli.main.main``) on tiny simulated data.

One ``golfer demo --quick`` run (simulate -> preprocess -> train -> predict -> evaluate -> viz
-> submit) provides data and a checkpoint; the other commands are then driven on it: a second
tiny training run, predict with one and with two checkpoints (the ensemble), the baseline,
evaluate (table, JSON, missing predictions), submit (parsed back and validated), viz, and the
errors for a corrupted checkpoint.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from golfer.cli.main import main
from golfer.predictions import Predictions

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def demo_dir(quick_demo: Path) -> Path:
    return quick_demo


def test_demo_outputs(demo_dir: Path) -> None:
    metrics = json.loads((demo_dir / "metrics.json").read_text())
    assert set(metrics) == {"golfer", "constant_velocity"}
    for summary in metrics.values():
        for key in ("soft_map", "map", "min_ade", "min_fde", "miss_rate", "overlap_rate"):
            assert np.isfinite(summary[key])
        assert summary["min_ade"] > 0
    report = (demo_dir / "report.md").read_text()
    assert "constant_velocity" in report and "Machine:" in report and "| train |" in report
    # The demo validates: TensorBoard curves and pictures, best.pt, a text log (issue 15).
    run = demo_dir / "run"
    assert (run / "checkpoints" / "best.pt").is_file() and list((run / "tb").iterdir())
    assert "validation: soft_map" in (run / "train.log").read_text()
    pngs = sorted((demo_dir / "viz").glob("*.png"))
    assert len(pngs) == 2 and all(p.stat().st_size > 10_000 for p in pngs)
    from golfer.challenge.submission import RequiredTargets, read_submission, validate_submission
    from golfer.io import read_scenarios

    required = RequiredTargets.from_scenarios(read_scenarios(demo_dir / "data" / "testing"))
    validate_submission(read_submission(demo_dir / "submission.tar.gz"), required)
    assert "report/index.html" in report and "report/viewer.html" in report


def test_demo_report_and_viewer_open_in_the_browser(demo_dir: Path, page: Any) -> None:
    from golfer.metrics import TargetMetrics

    metrics = json.loads((demo_dir / "report" / "metrics.json").read_text())
    rows = TargetMetrics.read_csv(demo_dir / "report" / "targets_golfer.csv")
    assert rows.num_targets == metrics["golfer"]["num_targets"]
    page.goto((demo_dir / "report" / "index.html").as_uri())
    assert "constant_velocity" in page.inner_text("table.board")
    assert page.locator("svg.chart").count() == 9
    page.locator("table.worst a").first.click()
    page.wait_for_function("window.golferViewer && window.golferViewer.ready")
    assert page.evaluate("window.golferViewer.drawn")["modes"] > 0
    n = len(list(read_scenarios_ids(demo_dir)))
    assert page.locator("#scenarios li").count() == n
    assert page.errors == []


def read_scenarios_ids(demo_dir: Path) -> list[str]:
    from golfer.io import read_scenarios

    return [s.scenario_id for s in read_scenarios(demo_dir / "data" / "validation")]


def _cli(*args: str | Path) -> int:
    return main([str(a) for a in args])


def _predict(data: str, out: Path, *checkpoints: Path, extra: tuple[str, ...] = ()) -> int:
    flags = [f for c in checkpoints for f in ("--checkpoint", str(c))]
    return _cli("predict", *flags, "--data", data, "--out", out, *extra)


def _submit(predictions: Path, data: str, out: Path, *metadata: str) -> int:
    return _cli("submit", "--predictions", predictions, "--data", data, "--out", out, *metadata)


def test_commands_on_demo_data(
    demo_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    val = str(demo_dir / "data" / "validation" / "*")
    test = str(demo_dir / "data" / "testing" / "*")
    run_a = demo_dir / "run"
    run_b = tmp_path / "run_b"
    overrides = [
        f"train.train_cache={demo_dir / 'cache'}",
        "train.max_steps=3",
        "train.warmup_steps=1",
        "train.seed=1",
        "train.val_data=null",
        "train.num_workers=0",
    ]
    train = ("train", "--config", "demo", *overrides, "--out", run_b)
    assert _cli(*train, "--no-progress", "--device", "cpu") == 0

    one = tmp_path / "one.npz"
    ens = tmp_path / "ens.npz"
    cv = tmp_path / "cv.npz"
    capsys.readouterr()
    assert _predict(val, one, run_a, extra=("--device", "cpu")) == 0
    # It names the checkpoint file it used (issue 15, point 6).
    said = capsys.readouterr().out
    assert re.search(r"checkpoint \S+/run/checkpoints/(best|last)\.pt \(step \d+\)", said), said
    ens_flags = ("--ensemble", "kmeans", "--batch-size", "7", "--device", "cpu")
    assert _predict(val, ens, run_a, run_b, extra=ens_flags) == 0
    assert _predict(val, cv, extra=("--baseline", "constant-velocity")) == 0
    p_one, p_ens, p_cv = Predictions.load(one), Predictions.load(ens), Predictions.load(cv)
    assert p_ens.num_modes == 6 and p_cv.num_modes == 1
    assert p_ens.num_targets == p_one.num_targets == p_cv.num_targets
    np.testing.assert_allclose(p_ens.scores.sum(axis=1), 1.0, rtol=1e-5)
    assert (np.diff(p_ens.scores, axis=1) <= 1e-7).all()  # sorted by score
    # The demo's own predictions of the same checkpoint are the same numbers.
    demo_pred = Predictions.load(demo_dir / "predictions" / "golfer.npz")
    order = np.lexsort((demo_pred.track_ids, demo_pred.scenario_ids))
    mine = np.lexsort((p_one.track_ids, p_one.scenario_ids))
    np.testing.assert_allclose(
        demo_pred.trajectories_xy[order], p_one.trajectories_xy[mine], atol=1e-3
    )

    capsys.readouterr()
    assert _cli("evaluate", "--predictions", ens, "--data", val) == 0
    table = capsys.readouterr().out
    assert "Soft mAP" in table and "TYPE_VEHICLE_5" in table and "Average" in table
    per_target = tmp_path / "targets.csv"
    assert (
        _cli("evaluate", "--predictions", cv, "--data", val, "--json", "--per-target", per_target)
        == 0
    )
    got = json.loads(capsys.readouterr().out)
    want = json.loads((demo_dir / "metrics.json").read_text())["constant_velocity"]
    assert got["summary"]["min_ade"] == pytest.approx(want["min_ade"])
    from golfer.metrics import TargetMetrics

    rows = TargetMetrics.read_csv(per_target)
    assert rows.num_targets == got["num_targets"]
    np.testing.assert_allclose(rows.aggregate()["min_ade"], got["min_ade"], atol=1e-5)

    # Predictions that do not cover the data: evaluate names the missing pairs.
    partial = tmp_path / "partial.npz"
    p_cv.select(np.arange(p_cv.num_targets) > 0).save(partial)
    assert _cli("evaluate", "--predictions", partial, "--data", val) == 2
    err = capsys.readouterr().err
    assert f"({p_cv.scenario_ids[0]}, {p_cv.track_ids[0]})" in err

    test_pred = tmp_path / "test.npz"
    assert _predict(test, test_pred, run_a, run_b) == 0
    sub = tmp_path / "sub.tar.gz"
    metadata = (
        "--account-name",
        "me@example.com",
        "--method-name",
        "smoke",
        "--authors",
        "A",
        "--authors",
        "B",
        "--affiliation",
        "X",
        "--description",
        "smoke test",
        "--uses-lidar-data",
        "false",
        "--uses-camera-data",
        "false",
        "--uses-public-model-pretraining",
        "false",
        "--num-model-parameters",
        "123456",
    )
    assert _submit(test_pred, test, sub, *metadata, "--max-scenarios-per-shard", "5") == 0
    from golfer.challenge.submission import RequiredTargets, read_submission, validate_submission
    from golfer.io import read_scenarios

    shards = read_submission(sub)
    validate_submission(shards, RequiredTargets.from_scenarios(read_scenarios(test)))
    assert len(shards) >= 2 and list(shards[0].authors) == ["A", "B"]
    assert shards[0].num_model_parameters == "123K" and shards[0].HasField("uses_lidar_data")
    # A submission missing a required target is refused and nothing is written.
    bad = tmp_path / "bad.tar.gz"
    p_test = Predictions.load(test_pred)
    p_test.select(np.arange(p_test.num_targets) > 0).save(partial)
    minimal = ("--account-name", "a", "--method-name", "m", "--num-model-parameters", "1K")
    assert _submit(partial, test, bad, *minimal) == 2
    assert "required targets have no prediction" in capsys.readouterr().err and not bad.exists()
    # The parameter count as users write it, or counted from the checkpoints (issue 15, point 1).
    account = ("--account-name", "a", "--method-name", "m")
    assert _submit(test_pred, test, sub, *account, "--num-model-parameters", "279k") == 0
    assert read_submission(sub)[0].num_model_parameters == "279K"
    assert (
        _submit(test_pred, test, sub, *account, "--checkpoint", run_a, "--checkpoint", run_b) == 0
    )
    from golfer.challenge import format_parameter_count
    from golfer.experiment import load_checkpoint

    count = 2 * sum(p.numel() for p in load_checkpoint(run_a).model.parameters())
    assert read_submission(sub)[0].num_model_parameters == format_parameter_count(count)
    assert _submit(test_pred, test, bad, *account) == 2
    assert "--num-model-parameters COUNT" in capsys.readouterr().err and not bad.exists()

    viz = tmp_path / "viz"
    viz_args = ("--data", val, "--predictions", ens, "--out", viz, "--max-scenarios", "1")
    assert _cli("viz", *viz_args) == 0
    from PIL import Image

    (png,) = viz.glob("*.png")
    with Image.open(png) as im:
        assert np.asarray(im.convert("L")).std() > 10

    # A corrupted checkpoint is a clear error, not a traceback.
    broken = tmp_path / "broken.pt"
    shutil.copy(run_a / "checkpoints" / "last.pt", broken)
    broken.write_bytes(broken.read_bytes()[:1000])
    capsys.readouterr()
    assert _predict(val, tmp_path / "x.npz", broken) == 2
    assert "broken.pt" in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()


def test_export_matches_the_checkpoint(demo_dir: Path, tmp_path: Path) -> None:
    import itertools

    import torch

    from golfer.data import collate, iter_scenario_samples
    from golfer.io import read_scenarios
    from golfer.model import run_exported
    from golfer.train import load_checkpoint

    out = tmp_path / "golfer.pt2"
    assert _cli("export", "--checkpoint", demo_dir / "run", "--out", out) == 0
    loaded = load_checkpoint(demo_dir / "run")
    features = loaded.config.features
    # Real samples padded to the exported sizes give the eager model's output.
    scenarios = read_scenarios(demo_dir / "data" / "validation")
    samples = list(itertools.islice(iter_scenario_samples(scenarios, features), 3))
    padded = collate(samples, num_agents=features.max_agents, num_polylines=features.max_polylines)
    with torch.no_grad():
        eager = loaded.model(padded)
    exported = run_exported(torch.export.load(out), padded)
    torch.testing.assert_close(exported.means, eager.means, rtol=1e-4, atol=1e-4)
    torch.testing.assert_close(exported.logits, eager.logits, rtol=1e-4, atol=1e-4)
    assert _cli("export", "--checkpoint", tmp_path / "missing", "--out", tmp_path / "x.pt2") == 2
