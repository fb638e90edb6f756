"""Reading and writing Scenario files: globs, GZIP, shards, bad records."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from golfer.errors import DataError, RecordError
from golfer.io import (
    ReadStats,
    iter_records,
    iter_scenario_records,
    read_scenarios,
    scenario_from_proto,
    write_records,
    write_scenarios,
)

from .conftest import assert_same, full_proto

REAL_IDS = ["637f20cafde22ff8", "ee519cf571686d19"]


def test_read_real_files_by_glob_list_and_directory(
    womd_dir: Path, one_scenario_path: Path, scenario_input_path: Path
) -> None:
    by_glob = [s.scenario_id for s in read_scenarios(str(womd_dir / "*_scenario*.tfrecord"))]
    assert by_glob == REAL_IDS
    by_list = [s.scenario_id for s in read_scenarios([one_scenario_path, scenario_input_path])]
    assert by_list == REAL_IDS


@pytest.mark.parametrize("compression", [None, "gzip"])
def test_write_read_round_trip(
    tmp_path: Path, one_scenario_path: Path, scenario_input_path: Path, compression: str | None
) -> None:
    scenarios = list(read_scenarios([one_scenario_path, scenario_input_path]))
    scenarios.append(scenario_from_proto(full_proto()))
    path = tmp_path / "out.tfrecord"
    assert write_scenarios(path, scenarios, compression=compression) == 3  # type: ignore[arg-type]
    back = list(read_scenarios(path))
    assert len(back) == 3
    for a, b in zip(scenarios, back):
        assert_same(a, b)


def test_not_a_scenario_record(
    one_scenario_path: Path, not_a_scenario_record: bytes, tmp_path: Path
) -> None:
    other = tmp_path / "other.tfrecord"
    write_records(other, [not_a_scenario_record])
    with pytest.raises(RecordError, match="record 0: not a Scenario") as info:
        list(read_scenarios(other))
    assert info.value.path == str(other) and info.value.index == 0
    mixed = tmp_path / "mixed.tfrecord"
    good = next(iter_records(one_scenario_path))
    write_records(mixed, [not_a_scenario_record, good, b"\x08\x01"])
    with pytest.raises(RecordError, match="record 0"):
        list(read_scenarios(mixed))
    stats = ReadStats()
    got = list(read_scenarios(mixed, skip_corrupt=True, stats=stats))
    assert [s.scenario_id for s in got] == [REAL_IDS[0]]
    assert (stats.records, stats.skipped) == (1, 2)
    assert "record 0" in stats.messages[0] and "record 2" in stats.messages[1]


def test_scenario_and_tf_example_files_read_alike(
    one_scenario_path: Path, one_example_path: Path, tmp_path: Path
) -> None:
    both = tmp_path / "both.tfrecord"
    write_records(
        both, [next(iter_records(one_example_path)), next(iter_records(one_scenario_path))]
    )
    got = list(read_scenarios([both, one_example_path]))
    assert [s.scenario_id for s in got] == ["a3bb37c25ce56418", REAL_IDS[0], "a3bb37c25ce56418"]
    assert got[0].metadata["source"] == "tf.Example" and got[1].metadata == {}


def test_bad_inputs(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="no files match"):
        list(read_scenarios(str(tmp_path / "*.tfrecord")))
    with pytest.raises(RecordError, match="no such file"):
        list(read_scenarios(tmp_path / "missing.tfrecord"))
    (tmp_path / "empty.tfrecord").write_bytes(b"")
    with pytest.raises(RecordError, match="empty file"):
        list(read_scenarios(tmp_path))
    stats = ReadStats()
    assert list(read_scenarios(tmp_path, skip_corrupt=True, stats=stats)) == []
    assert stats.skipped == 1


def test_shards_split_scenarios_across_files(tmp_path: Path) -> None:
    base = full_proto()
    for f in range(3):
        scenarios = []
        for k in range(f + 1):
            msg = type(base)()
            msg.CopyFrom(base)
            msg.scenario_id = f"f{f}-{k}"
            scenarios.append(scenario_from_proto(msg))
        write_scenarios(tmp_path / f"s{f}.tfrecord", scenarios)
    every = [s.scenario_id for s in read_scenarios(tmp_path)]
    assert len(every) == 6
    shards = [
        [s.scenario_id for s in read_scenarios(tmp_path, shard_index=k, num_shards=4)]
        for k in range(4)
    ]
    assert sorted(i for shard in shards for i in shard) == sorted(every)
    assert [len(s) for s in shards] == [2, 2, 1, 1]
    located = [(p.name, i) for p, i, _ in iter_scenario_records(tmp_path)]
    assert located == [("s0.tfrecord", 0), ("s1.tfrecord", 0), ("s1.tfrecord", 1)] + [
        ("s2.tfrecord", k) for k in range(3)
    ]


def test_write_scenarios_is_atomic(tmp_path: Path, one_scenario_path: Path) -> None:
    path = tmp_path / "out.tfrecord"
    shutil.copy(one_scenario_path, path)

    def broken():  # type: ignore[no-untyped-def]
        yield scenario_from_proto(full_proto())
        raise RuntimeError("simulator crashed")

    with pytest.raises(RuntimeError):
        write_scenarios(path, broken())
    assert [s.scenario_id for s in read_scenarios(path)] == [REAL_IDS[0]]
    assert [p.name for p in tmp_path.iterdir()] == ["out.tfrecord"]
