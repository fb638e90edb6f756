"""The HTML evaluation report: contents from ``golfer evaluate --report``, and the page in Chromium."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from golfer.cli.main import main
from golfer.metrics import TargetMetrics, evaluate_predictions
from golfer.pipeline.report import worst_targets
from golfer.predict.baseline import ConstantVelocityConfig, constant_velocity_scenario
from golfer.viz.charts import bar_chart, histogram


def test_bar_chart_leaves_out_absent_breakdowns() -> None:
    svg = bar_chart("t", ["a", "b"], ["x", "y"], np.array([[1.0, -1.0], [2.0, np.nan]]))
    assert svg.count("<rect x=") - 2 == 2  # two bars plus the two legend swatches
    assert "x a: 1" in svg and "y a: 2" in svg
    assert "<polyline" in histogram("h", ["x"], [np.array([1.0, 2.0, np.nan])], "m")


def test_worst_targets_rank_by_the_last_measured_fde() -> None:
    fde = np.array([[1.0, 2.0, 3.0], [1.0, 9.0, np.nan], [np.nan] * 3, [0.0, 0.0, 5.0]])
    t = TargetMetrics(
        scenario_ids=np.array(list("abcd")),
        track_ids=np.arange(4, dtype=np.int64),
        object_types=np.ones(4, np.int64),
        trajectory_types=np.zeros(4, np.int64),
        time_names=("3s", "5s", "8s"),
        min_ade=fde,
        min_fde=fde,
        miss=np.zeros((4, 3)),
        overlap=np.zeros((4, 3)),
        best_mode=np.zeros((4, 3), np.int64),
        best_mode_probability=np.ones((4, 3)),
        mode_probabilities=np.ones((4, 1)),
    )
    assert worst_targets(t, 10).tolist() == [1, 3, 0]  # 9 (at 5 s), 5, 3; unmeasured left out
    assert worst_targets(t, 1).tolist() == [1]


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory: pytest.TempPathFactory, one_scenario_path: Path) -> Path:
    """``golfer evaluate --report`` of two constant-velocity variants on the real scenario."""
    from golfer.io import read_scenarios

    out = tmp_path_factory.mktemp("report")
    sc = next(iter(read_scenarios(one_scenario_path)))
    for name, factors in (("modes3", (0.5, 1.0, 1.5)), ("plain", (1.0,))):
        constant_velocity_scenario(sc, ConstantVelocityConfig(factors)).save(out / f"{name}.npz")
    args = ["evaluate", "--data", str(one_scenario_path), "--report", str(out / "report")]
    args += [
        "--predictions",
        f"golfer={out / 'modes3.npz'}",
        "--predictions",
        str(out / "plain.npz"),
    ]
    assert main(args) == 0
    return out / "report"


def test_report_files_agree_with_evaluate(report_dir: Path, one_scenario_path: Path) -> None:
    from golfer.io import read_scenarios
    from golfer.predictions import Predictions

    assert {p.name for p in report_dir.iterdir()} == {
        "index.html",
        "viewer.html",
        "metrics.json",
        "targets_golfer.csv",
        "targets_plain.csv",
    }
    metrics = json.loads((report_dir / "metrics.json").read_text())
    pred = Predictions.load(report_dir.parent / "modes3.npz")
    direct = evaluate_predictions(pred, read_scenarios(one_scenario_path))
    assert metrics["golfer"]["summary"]["min_ade"] == pytest.approx(direct.summary.min_ade)
    rows = list(csv.DictReader((report_dir / "targets_golfer.csv").open()))
    assert len(rows) == direct.num_targets == 3
    page = (report_dir / "index.html").read_text()
    for section in (
        "Leaderboard",
        "by type and horizon",
        "per-target minFDE",
        "Calibration",
        "Worst targets",
        "Provenance",
    ):
        assert section in page
    assert f"{direct.summary.min_ade:.4f}" in page
    assert "sha256" in page and "motion_data_one_scenario.tfrecord" in page
    links = re.findall(r'href="viewer\.html#scenario=(\w+)&amp;track=(\d+)"', page)
    assert {int(t) for _, t in links} == {2320, 1676, 1675}
    assert page.count('<svg xmlns="http://www.w3.org/2000/svg" class="thumb"') == 3


def test_report_and_its_viewer_link_in_the_browser(page: Any, report_dir: Path) -> None:
    page.goto((report_dir / "index.html").as_uri())
    assert page.locator("svg.chart").count() == 6 + 2 + 1  # metrics, distributions, calibration
    assert page.locator("table.board").first.locator("tr").count() == 3  # header + two files
    shot = page.screenshot(full_page=True)
    assert len(shot) > 20_000
    page.locator("table.worst a").first.click()
    page.wait_for_function("window.golferViewer && window.golferViewer.ready")
    assert "viewer.html#scenario=" in page.url
    assert page.evaluate("window.golferViewer.drawn")["modes"] == 3 * (3 + 1)
    assert page.errors == []
