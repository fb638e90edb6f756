"""``golfer inspect`` on the real files and on bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from golfer.cli.main import main
from golfer.io import iter_records, write_records


def test_json_matches_expected(
    womd_dir: Path,
    one_scenario_path: Path,
    scenario_input_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    expected = (womd_dir / "inspect_expected.jsonl").read_text().splitlines()
    assert main(["inspect", str(one_scenario_path), "--json"]) == 0
    assert capsys.readouterr().out.splitlines() == expected[:1]
    assert main(["inspect", str(scenario_input_path), "--json"]) == 0
    assert capsys.readouterr().out.splitlines() == expected[1:]
    assert main(["inspect", str(one_scenario_path), str(scenario_input_path), "--json"]) == 0
    assert capsys.readouterr().out.splitlines() == expected
    assert main(["inspect", str(womd_dir / "*_scenario*.tfrecord"), "--json"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [json.loads(line) for line in out] == [json.loads(line) for line in expected]
    # Same keys in the same order, not only the same content.
    assert [list(json.loads(line)) for line in out] == [list(json.loads(line)) for line in expected]
    assert out == expected


def test_readable_summary(one_scenario_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(one_scenario_path)]) == 0
    captured = capsys.readouterr()
    assert "scenario 637f20cafde22ff8" in captured.out
    assert f"{one_scenario_path}, record 0" in captured.out
    assert "tracks             83 (vehicle 70, pedestrian 10, cyclist 3, other 0)" in captured.out
    assert "2320 (pedestrian, difficulty 1)" in captured.out
    assert "map points         19636" in captured.out
    assert "1 scenario(s)" in captured.err


def _error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    assert captured.err.splitlines()[-1].startswith("golfer inspect: error: ")
    return captured.err


def test_bad_files(
    tmp_path: Path,
    one_scenario_path: Path,
    not_a_scenario_record: bytes,
    capsys: pytest.CaptureFixture[str],
) -> None:
    missing = tmp_path / "missing.tfrecord"
    assert "missing.tfrecord: no such file" in _error(capsys, ["inspect", str(missing)])
    empty = tmp_path / "empty.tfrecord"
    empty.write_bytes(b"")
    assert "empty.tfrecord: empty file" in _error(capsys, ["inspect", str(empty)])
    empty_dir = tmp_path / "dir"
    empty_dir.mkdir()
    assert "no record files" in _error(capsys, ["inspect", str(empty_dir)])
    assert "no files match" in _error(capsys, ["inspect", str(tmp_path / "*.nothing")])
    other = tmp_path / "other.tfrecord"
    write_records(other, [not_a_scenario_record])
    assert "record 0: not a Scenario" in _error(capsys, ["inspect", str(other)])
    raw = one_scenario_path.read_bytes()
    truncated = tmp_path / "truncated.tfrecord"
    truncated.write_bytes(raw[: len(raw) // 2])
    assert "truncated.tfrecord, record 0: truncated" in _error(capsys, ["inspect", str(truncated)])
    corrupt = tmp_path / "corrupt.tfrecord"
    data = bytearray(raw)
    data[1000] ^= 0x10
    corrupt.write_bytes(bytes(data))
    assert "corrupt.tfrecord, record 0: corrupted data checksum" in _error(
        capsys, ["inspect", str(corrupt)]
    )
    data = bytearray(raw)
    data[3] ^= 0x10
    corrupt.write_bytes(bytes(data))
    assert "record 0: corrupted length checksum" in _error(capsys, ["inspect", str(corrupt)])


def test_skip_corrupt(
    tmp_path: Path,
    one_scenario_path: Path,
    not_a_scenario_record: bytes,
    capsys: pytest.CaptureFixture[str],
) -> None:
    good = next(iter_records(one_scenario_path))
    bad = not_a_scenario_record
    path = tmp_path / "mixed.tfrecord"
    write_records(path, [bad, good])
    assert "record 0" in _error(capsys, ["inspect", str(path), "--json"])
    assert main(["inspect", str(path), "--json", "--skip-corrupt"]) == 0
    captured = capsys.readouterr()
    assert [json.loads(line)["scenario_id"] for line in captured.out.splitlines()] == [
        "637f20cafde22ff8"
    ]
    assert "skipped 1 corrupt record(s); read 1 scenario(s)" in captured.err
    only_bad = tmp_path / "bad.tfrecord"
    write_records(only_bad, [bad])
    assert "no readable scenarios" in _error(capsys, ["inspect", str(only_bad), "--skip-corrupt"])


def test_console_script(one_scenario_path: Path, tmp_path: Path) -> None:
    exe = Path(sys.executable).with_name("golfer")
    command = [str(exe)] if exe.exists() else [sys.executable, "-m", "golfer"]
    ok = subprocess.run(
        [*command, "inspect", str(one_scenario_path), "--json"],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["scenario_id"] == "637f20cafde22ff8"
    bad = subprocess.run(
        [*command, "inspect", str(tmp_path / "missing.tfrecord")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2
    assert "no such file" in bad.stderr and "Traceback" not in bad.stderr


def test_a_tf_example_says_so(one_example_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(one_example_path), "--json"]) == 0
    line = json.loads(capsys.readouterr().out)
    assert line["scenario_id"] == "a3bb37c25ce56418" and line["num_tracks"] == 128
    assert (line["source"], line["map_may_be_cut"]) == ("tf.Example", True)
    assert main(["inspect", str(one_example_path)]) == 0
    out = capsys.readouterr().out
    assert (
        "record layout      tf.Example (its roadgraph fills the layout: the map may be cut)" in out
    )
