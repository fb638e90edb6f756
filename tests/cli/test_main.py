"""Errors of the environment end every command with one line and a non-zero exit (issue 17, 10)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from golfer.cli.main import main

REPO = Path(__file__).resolve().parents[2]


def _fails(capsys: pytest.CaptureFixture[str], args: list[str], expect: str) -> None:
    capsys.readouterr()
    rc = main(args)
    err = capsys.readouterr().err
    assert rc != 0, err
    lines = err.strip().splitlines()
    assert lines and "Traceback" not in err, err
    assert expect in lines[-1], err
    assert lines[-1].startswith(f"golfer {args[0]}: "), err


def test_outputs_that_cannot_be_written(
    tmp_path: Path, one_scenario_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "a_folder"
    folder.mkdir()
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    base = ["predict", "--baseline", "constant-velocity", "--data", str(one_scenario_path)]
    _fails(capsys, [*base, "--out", str(folder)], f"{folder}: is a directory")
    _fails(capsys, [*base, "--out", str(blocker / "p.npz")], f"{blocker}: is a file")
    assert blocker.read_text() == "x" and not list(folder.iterdir())


def test_configs_that_are_empty_or_not_text(
    tmp_path: Path, one_scenario_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff")
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    out = tmp_path / "cache"
    pre = ["preprocess", "--data", str(one_scenario_path), "--out", str(out), "--no-progress"]
    _fails(capsys, [*pre, "--config", str(binary)], "not a YAML text file")
    _fails(capsys, [*pre, "--config", str(empty)], "config file is empty")
    _fails(capsys, ["train", "--config", str(binary), "--out", str(tmp_path / "r")], "not a YAML")


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads and writes regardless of permissions")
def test_unreadable_input_and_read_only_output(
    tmp_path: Path, one_scenario_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    locked = tmp_path / "locked.tfrecord"
    locked.write_bytes(one_scenario_path.read_bytes())
    locked.chmod(0)
    base = ["predict", "--baseline", "constant-velocity", "--out", str(tmp_path / "p.npz")]
    _fails(capsys, [*base, "--data", str(locked)], "ermission denied")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    pred = ["predict", "--baseline", "constant-velocity", "--data", str(one_scenario_path)]
    _fails(capsys, [*pred, "--out", str(ro / "p.npz")], "ermission denied")


def test_a_closed_pipe_is_one_line(tmp_path: Path, one_scenario_path: Path) -> None:
    # `golfer evaluate --json | head` printed a BrokenPipeError traceback.
    preds = tmp_path / "cv.npz"
    args = ["predict", "--baseline", "constant-velocity", "--data", str(one_scenario_path)]
    assert main([*args, "--out", str(preds)]) == 0
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    code = (
        "import sys; from golfer.cli.main import main; "
        "sys.exit(main(['evaluate', '--predictions', sys.argv[2], '--data', sys.argv[1], "
        "'--json']))"
    )
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before anything is written
    proc = subprocess.run(
        [sys.executable, "-c", code, str(one_scenario_path), str(preds)],
        stdout=write_end,
        stderr=subprocess.PIPE,
        env=env,
        text=True,
        timeout=120,
    )
    os.close(write_end)
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr, proc.stderr
    assert (
        proc.stderr.strip().splitlines()[-1] == "golfer evaluate: output closed early (broken pipe)"
    )
