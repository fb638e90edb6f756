"""Long commands show progress when stderr is not a terminal, and --no-progress silences it."""

from __future__ import annotations

from pathlib import Path

import pytest

from golfer.cli.main import main


def test_predict_evaluate_viz_show_progress_in_logs(
    one_scenario_path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # issue 15, point 3: these printed progress only on a terminal (capsys is not one).
    data = str(one_scenario_path)
    cv = tmp_path / "cv.npz"
    assert (
        main(["predict", "--baseline", "constant-velocity", "--data", data, "--out", str(cv)]) == 0
    )
    capsys.readouterr()
    assert main(["evaluate", "--predictions", str(cv), "--data", data]) == 0
    err = capsys.readouterr().err
    assert "evaluate: done, 1 scenario in" in err
    viz = ["viz", "--data", data, "--predictions", str(cv), "--out", str(tmp_path / "v")]
    assert main(viz) == 0
    assert "viz: done, 1 scenario in" in capsys.readouterr().err
    assert main([*viz, "--no-progress"]) == 0
    assert "viz:" not in capsys.readouterr().err
