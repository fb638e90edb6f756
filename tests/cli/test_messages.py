"""Commands that used to do nothing silently, or said too little (issue 15, points 5 and 6)."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from golfer.cli.main import main


@pytest.fixture
def cv_of_one(one_scenario_path: Path, tmp_path: Path) -> Path:
    out = tmp_path / "cv.npz"
    args = ["predict", "--baseline", "constant-velocity", "--data", str(one_scenario_path)]
    assert main([*args, "--out", str(out), "--no-progress"]) == 0
    return out


def test_evaluate_on_other_data_says_no_scenario_matched(
    cv_of_one: Path, scenario_input_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    capsys.readouterr()
    other = ["evaluate", "--predictions", str(cv_of_one), "--data", str(scenario_input_path)]
    # --allow-missing on the wrong data exited 0 with a table of "-".
    assert main([*other, "--allow-missing", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "no required target of the data has a prediction" in err
    assert "no scenario id matched at all" in err and "637f20cafde22ff8" in err
    # Without it, the missing pairs were listed but not that nothing matched at all.
    assert main([*other, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "predictions do not cover" in err and "no scenario id matched at all" in err


def test_evaluate_table_explains_rows_units_and_soft_map(
    cv_of_one: Path, one_scenario_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    capsys.readouterr()
    args = ["evaluate", "--predictions", str(cv_of_one), "--data", str(one_scenario_path)]
    assert main([*args, "--no-progress"]) == 0
    table = capsys.readouterr().out
    assert "TYPE_VEHICLE_5 (3s)" in table and "TYPE_CYCLIST_15 (8s)" in table
    assert "5 = 3 s, 9 = 5 s, 15 = 8 s" in table and "in metres" in table
    assert "Soft mAP differs from mAP only where" in table


def test_viz_warns_when_no_drawn_scenario_has_predictions(
    cv_of_one: Path, scenario_input_path: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    args = ["viz", "--data", str(scenario_input_path), "--predictions", str(cv_of_one)]
    with caplog.at_level(logging.WARNING, logger="golfer.viz"):
        assert main([*args, "--out", str(tmp_path / "v"), "--no-progress"]) == 0
    assert "the predictions hold none of the 1 drawn scenario(s)" in caplog.text


def test_predict_says_what_predicted(
    one_scenario_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["predict", "--baseline", "constant-velocity", "--data", str(one_scenario_path)]
    out = ["--out", str(tmp_path / "cv.npz"), "--no-progress"]
    assert main([*args, *out, "--speed-factor", "1", "--speed-factor", "0.5"]) == 0
    line = capsys.readouterr().out
    assert "constant velocity, speed factor(s) 1, 0.5" in line and "((" not in line
