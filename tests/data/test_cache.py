"""The cache: round trip, resumability, config checks, skips, and the loaders over it."""

from __future__ import annotations

import dataclasses
import importlib
import json
import shutil
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from golfer.data import (
    CacheDataset,
    FeatureConfig,
    build_samples,
    preprocess,
)
from golfer.data.cache import FORMAT_VERSION
from golfer.data.sample import SKIP_CORRUPT_RECORD, SKIP_NO_TARGETS, SKIP_TARGET_INVALID
from golfer.errors import ConfigError, DataError
from golfer.io import write_scenarios
from golfer.scenario import Scenario

CONFIG = FeatureConfig()


def _variants(base: Scenario, n: int, offset: int = 0) -> list[Scenario]:
    """``n`` scenarios with distinct ids and moved tracks (each with its 2 targets)."""
    out = []
    for i in range(n):
        tracks = dataclasses.replace(base.tracks, x=base.tracks.x + i, y=base.tracks.y - 0.5 * i)
        out.append(dataclasses.replace(base, scenario_id=f"s{offset + i:03d}", tracks=tracks))
    return out


@pytest.fixture
def scenario_files(tmp_path: Path, scenario: Scenario) -> list[Path]:
    paths = [tmp_path / "in" / "a.tfrecord", tmp_path / "in" / "b.tfrecord"]
    paths[0].parent.mkdir()
    write_scenarios(paths[0], _variants(scenario, 3))
    no_targets = dataclasses.replace(
        scenario,
        scenario_id="empty",
        tracks_to_predict=np.zeros(0, np.int64),
        tracks_to_predict_difficulty=np.zeros(0, np.int8),
    )
    write_scenarios(paths[1], [*_variants(scenario, 2, offset=3), no_targets])
    return paths


def test_round_trip_equals_fresh_build(tmp_path: Path, scenario_files: list[Path]) -> None:
    cache = tmp_path / "cache"
    summary = preprocess(str(tmp_path / "in" / "*.tfrecord"), cache, CONFIG, progress=False)
    assert (summary.scenarios, summary.samples, summary.shards_written) == (6, 10, 2)
    assert summary.skipped == {SKIP_NO_TARGETS: 1}
    assert summary.total_bytes_on_disk > 0
    ds = CacheDataset(cache, CONFIG)
    assert len(ds) == 10
    from golfer.io import read_scenarios

    fresh = [s for sc in read_scenarios(scenario_files) for s in build_samples(sc, CONFIG).samples]
    got = {(s.scenario_id, s.track_id): s for s in (ds[i] for i in range(len(ds)))}
    assert len(got) == 10
    for want in fresh:
        s = got[(want.scenario_id, want.track_id)]
        np.testing.assert_allclose(s.agent_tokens, want.agent_tokens, atol=0.04)
        np.testing.assert_allclose(s.road_tokens, want.road_tokens, atol=0.04)
        np.testing.assert_array_equal(s.future_xy, want.future_xy)  # fp32: exact
        np.testing.assert_array_equal(s.origin_xy, want.origin_xy)
        for name in (
            "agent_token_mask",
            "agent_object_types",
            "agent_is_sdc",
            "road_token_mask",
            "road_kinds",
            "road_types",
            "road_signal_states",
            "future_mask",
        ):
            np.testing.assert_array_equal(getattr(s, name), getattr(want, name), err_msg=name)
        assert (s.heading, s.object_type) == (want.heading, want.object_type)


def test_rerun_resumes_and_checks_config(tmp_path: Path, scenario_files: list[Path]) -> None:
    cache = tmp_path / "cache"
    data = str(tmp_path / "in")
    preprocess(data, cache, CONFIG, progress=False)
    again = preprocess(data, cache, CONFIG, progress=False)
    assert (again.shards_written, again.shards_resumed, again.total_samples) == (0, 2, 10)
    # A shard lost (or never finished) is redone; a killed run's temporary dir is cleaned up.
    shards = sorted((cache / "shards").iterdir())
    shutil.rmtree(shards[0])
    (cache / "shards" / f".tmp-{shards[0].name}-999").mkdir()
    redo = preprocess(data, cache, CONFIG, progress=False)
    assert (redo.shards_written, redo.shards_resumed, redo.total_samples) == (1, 1, 10)
    assert not list((cache / "shards").glob(".tmp-*"))
    other = dataclasses.replace(CONFIG, max_polylines=128, road_radius_m=50.0)
    with pytest.raises(DataError, match=r"max_polylines: 128 != 256.*road_radius_m: 50.0 != 100.0"):
        preprocess(data, cache, other, progress=False)
    with pytest.raises(DataError, match="max_polylines"):
        CacheDataset(cache, other)
    with pytest.raises(DataError, match="all_agents"):
        CacheDataset(cache, CONFIG, all_agents=True)


def test_machine_shards_split_the_files(tmp_path: Path, scenario_files: list[Path]) -> None:
    cache = tmp_path / "cache"
    first = preprocess(str(tmp_path / "in"), cache, num_shards=2, shard_index=0, progress=False)
    second = preprocess(str(tmp_path / "in"), cache, num_shards=2, shard_index=1, progress=False)
    assert first.input_files == second.input_files == 1
    assert first.samples + second.samples == len(CacheDataset(cache)) == 10
    with pytest.raises(ConfigError, match="shard_index"):
        preprocess(str(tmp_path / "in"), cache, num_shards=2, shard_index=2, progress=False)
    with pytest.raises(ConfigError, match="all_agents"):
        preprocess(str(tmp_path / "in"), cache, split="validation", all_agents=True, progress=False)


def test_workers_and_bad_records(
    tmp_path: Path, scenario_files: list[Path], scenario: Scenario
) -> None:
    bad = tmp_path / "in" / "c.tfrecord"
    valid = scenario.tracks.valid.copy()
    valid[0, 10] = False
    write_scenarios(
        bad,
        [
            dataclasses.replace(
                scenario,
                scenario_id="bad",
                tracks=dataclasses.replace(scenario.tracks, valid=valid),
            )
        ],
    )
    raw = bytearray(bad.read_bytes())
    (tmp_path / "in" / "d.tfrecord").write_bytes(bytes(raw) + bytes(raw[:-1]) + b"\x00")  # bad CRC
    cache = tmp_path / "cache"
    # Issue 17 (11): a corrupt record stops the run, naming it, unless skip_corrupt says otherwise.
    with pytest.raises(DataError, match=r"d.tfrecord, record 1: corrupted data checksum"):
        preprocess(str(tmp_path / "in"), cache, workers=2, progress=False)
    summary = preprocess(str(tmp_path / "in"), cache, workers=2, progress=False, skip_corrupt=True)
    assert summary.shards_written + summary.shards_resumed == 4
    assert summary.corrupt_records == [
        f"{tmp_path / 'in' / 'd.tfrecord'}, record 1: corrupted data checksum"
    ]
    fresh = preprocess(
        str(tmp_path / "in"), tmp_path / "fresh", workers=2, progress=False, skip_corrupt=True
    )
    assert fresh.skipped == Counter(
        {SKIP_NO_TARGETS: 1, SKIP_TARGET_INVALID: 2, SKIP_CORRUPT_RECORD: 1}
    )
    assert fresh.samples == 10 + 2  # track 1 of each "bad" scenario


def test_not_a_cache_and_empty_cache(tmp_path: Path, scenario: Scenario) -> None:
    with pytest.raises(DataError, match="no such cache"):
        CacheDataset(tmp_path / "missing")
    (tmp_path / "x").mkdir()
    with pytest.raises(DataError, match="not a golfer cache"):
        CacheDataset(tmp_path / "x")
    empty = dataclasses.replace(
        scenario,
        tracks_to_predict=np.zeros(0, np.int64),
        tracks_to_predict_difficulty=np.zeros(0, np.int8),
    )
    write_scenarios(tmp_path / "e.tfrecord", [empty])
    preprocess(tmp_path / "e.tfrecord", tmp_path / "c", progress=False)
    with pytest.raises(DataError, match="no samples"):
        CacheDataset(tmp_path / "c")


def _first_shard(cache: Path) -> Path:
    return sorted((cache / "shards").iterdir())[0]


def _edit_shard_meta(shard: Path, edit: Callable[[dict[str, Any]], None]) -> None:
    meta = json.loads((shard / "shard.json").read_text())
    edit(meta)
    (shard / "shard.json").write_text(json.dumps(meta))


def _old_layout(meta: dict[str, Any]) -> None:
    # The first development layout: padded tokens, no per-state or per-point offsets.
    for name in ("agent_states", "state_offsets", "road_xy", "road_dir", "point_offsets"):
        del meta["arrays"][name]
    meta["arrays"]["agent_tokens"] = {"dtype": "float16", "shape": [meta["samples"], 11, 11]}


def _drop_last_road_kind(shard: Path) -> None:
    # Array file and metadata agree with each other, but no longer with the offsets.
    data = (shard / "road_kinds.bin").read_bytes()
    (shard / "road_kinds.bin").write_bytes(data[:-1])
    _edit_shard_meta(shard, lambda m: m["arrays"]["road_kinds"].update(shape=[len(data) - 1]))


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda s: _edit_shard_meta(s, _old_layout), "missing arrays agent_states, point_offsets"),
        (lambda s: _edit_shard_meta(s, lambda m: m.pop("samples")), "no samples"),
        (lambda s: (s / "road_xy.bin").unlink(), r"road_xy\.bin: missing shard array"),
        (lambda s: (s / "heading.bin").write_bytes(b"\0" * 3), r"heading\.bin: 3 bytes"),
        (_drop_last_road_kind, r"road_offsets end at (\d+), but road_kinds has (?!\1)\d+ rows"),
        (
            lambda s: _edit_shard_meta(s, lambda m: m["arrays"]["heading"].update(dtype="float32")),
            "heading is float32",
        ),
    ],
)
def test_damaged_or_old_shard_is_a_data_error_naming_it(
    tmp_path: Path,
    scenario_files: list[Path],
    damage: Callable[[Path], None],
    message: str,
) -> None:
    cache = tmp_path / "cache"
    preprocess(str(tmp_path / "in"), cache, CONFIG, progress=False)
    shard = _first_shard(cache)
    damage(shard)
    with pytest.raises(DataError, match=message) as info:
        CacheDataset(cache, CONFIG)
    assert shard.name in str(info.value)


def test_cache_of_another_format_version_is_refused(
    tmp_path: Path, scenario_files: list[Path]
) -> None:
    cache = tmp_path / "cache"
    preprocess(str(tmp_path / "in"), cache, CONFIG, progress=False)
    meta = json.loads((cache / "cache.json").read_text())
    meta["format_version"] = 1
    (cache / "cache.json").write_text(json.dumps(meta))
    for build in (lambda: CacheDataset(cache), lambda: preprocess(cache.parent / "in", cache)):
        with pytest.raises(DataError, match=r"cache format version 1.*preprocess again"):
            build()
    meta["format_version"] = FORMAT_VERSION
    del meta["split"]
    (cache / "cache.json").write_text(json.dumps(meta))
    with pytest.raises(DataError, match=r"cache\.json: malformed cache metadata \('split'\)"):
        CacheDataset(cache)


def test_a_failing_scenario_names_file_and_record(
    tmp_path: Path, scenario_files: list[Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    # The package re-exports the function under the module's name: fetch the module itself.
    preprocess_module = importlib.import_module("golfer.data.preprocess")
    real = preprocess_module.build_samples

    def fail_on_s001(scenario: Scenario, *args: Any, **kwargs: Any) -> Any:
        if scenario.scenario_id == "s001":
            raise DataError("inconsistent sample")
        return real(scenario, *args, **kwargs)

    monkeypatch.setattr(preprocess_module, "build_samples", fail_on_s001)
    cache = tmp_path / "cache"
    with pytest.raises(DataError, match=r"a\.tfrecord, record 1 \(scenario s001\): inconsistent"):
        preprocess(scenario_files[0], cache, CONFIG, progress=False)
    assert not list((cache / "shards").iterdir())  # the shard was aborted, not half-written


def test_a_far_away_sdc_saturates_instead_of_overflowing_fp16(
    tmp_path: Path, scenario: Scenario
) -> None:
    # Issue 17 (5): the SDC is always kept, however far; 1e6 m overflowed the fp16 cache to inf.
    tracks = scenario.tracks
    x = tracks.x.copy()
    x[2] += 1e6
    far = dataclasses.replace(scenario, tracks=dataclasses.replace(tracks, x=x))
    write_scenarios(tmp_path / "far.tfrecord", [far])
    preprocess(tmp_path / "far.tfrecord", tmp_path / "cache", CONFIG, progress=False)
    ds = CacheDataset(tmp_path / "cache", CONFIG)
    for i in range(len(ds)):
        s = ds[i]
        assert np.isfinite(s.agent_tokens).all() and np.isfinite(s.road_tokens).all()
        assert s.agent_is_sdc.any()


# --- resumption trusts content, not names (issue 17, points 2 and 8) ----------------------


def test_a_repaired_input_is_read_again(tmp_path: Path, scenario: Scenario) -> None:
    # Same file name and size, other content: main reported "already done" with the old samples.
    path = tmp_path / "in.tfrecord"
    write_scenarios(path, _variants(scenario, 2))
    preprocess(path, tmp_path / "cache", CONFIG, progress=False)
    moved = _variants(scenario, 2, offset=50)  # same sizes, other ids and positions
    write_scenarios(path, moved)
    summary = preprocess(path, tmp_path / "cache", CONFIG, progress=False)
    assert (summary.shards_written, summary.shards_resumed, summary.shards_rebuilt) == (1, 0, 1)
    ds = CacheDataset(tmp_path / "cache", CONFIG)
    assert {ds[i].scenario_id for i in range(len(ds))} == {"s050", "s051"}


@pytest.mark.parametrize("damage", ["truncate", "delete", "nan", "flip"])
def test_a_damaged_shard_is_rebuilt_on_resume(
    tmp_path: Path, scenario: Scenario, damage: str
) -> None:
    path = tmp_path / "in.tfrecord"
    write_scenarios(path, _variants(scenario, 2))
    cache = tmp_path / "cache"
    preprocess(path, cache, CONFIG, progress=False)
    (shard,) = (cache / "shards").iterdir()
    before = {p.name: p.read_bytes() for p in shard.iterdir()}
    target = shard / ("future_xy.bin" if damage in ("nan", "flip") else "road_xy.bin")
    if damage == "truncate":
        target.write_bytes(target.read_bytes()[:-6])
    elif damage == "delete":
        target.unlink()
    elif damage == "nan":
        values = np.fromfile(target, np.float32)
        values[3] = np.nan
        values.tofile(target)
    else:
        data = bytearray(target.read_bytes())
        data[5] ^= 0x10
        target.write_bytes(bytes(data))
    summary = preprocess(path, cache, CONFIG, progress=False)
    assert (summary.shards_written, summary.shards_resumed, summary.shards_rebuilt) == (1, 0, 1)
    (again,) = (cache / "shards").iterdir()
    after = {p.name: p.read_bytes() for p in again.iterdir()}
    assert {k: v for k, v in after.items() if k != "shard.json"} == {
        k: v for k, v in before.items() if k != "shard.json"
    }


def test_concurrent_runs_leave_each_others_temporaries_alone(
    tmp_path: Path, scenario: Scenario
) -> None:
    # Point 8: a run removed every ".tmp-NAME-*" of the shards it was about to build, including
    # those a concurrent run was writing into (FileNotFoundError there).
    import subprocess

    from golfer.atomic import owner_tag
    from golfer.data.preprocess import shard_name

    path = tmp_path / "in.tfrecord"
    write_scenarios(path, _variants(scenario, 2))
    cache = tmp_path / "cache"
    (cache / "shards").mkdir(parents=True)
    host = owner_tag().rpartition(".")[0]
    other_run = subprocess.Popen(["sleep", "60"])  # stands for a concurrent preprocess
    try:
        live_tmp = cache / "shards" / f".tmp-{shard_name(path)}-{host}.{other_run.pid}"
        live_tmp.mkdir()
        (live_tmp / "track_id.bin").write_bytes(b"half written")
        done = subprocess.Popen(["true"])
        done.wait()
        dead_tmp = cache / "shards" / f".tmp-{shard_name(path)}-{host}.{done.pid}"
        dead_tmp.mkdir()
        summary = preprocess(path, cache, CONFIG, progress=False)
        assert summary.shards_written == 1
        assert (live_tmp / "track_id.bin").read_bytes() == b"half written"
        assert not dead_tmp.exists()
    finally:
        other_run.kill()
        other_run.wait()


@pytest.mark.parametrize("content", ["empty", "random", "tf_example"])
def test_input_with_no_scenario_is_an_error_not_an_empty_shard(
    tmp_path: Path, content: str
) -> None:
    # Point 11: rc 0 and an empty shard for an empty file, random bytes or tf.Example records.
    from golfer.io.tfrecord import frame_record

    path = tmp_path / "in.tfrecord"
    if content == "empty":
        path.write_bytes(b"")
    elif content == "random":
        path.write_bytes(np.random.default_rng(0).integers(0, 256, 5000, np.uint8).tobytes())
    else:  # a tf.Example: features { feature { key: "x" value { float_list { value: 1 } } } }
        example = bytes.fromhex("0a120a100a01781208120a0a08000080") + b"\x3f"
        path.write_bytes(frame_record(example) * 3)
    for skip in (False, True):
        with pytest.raises(DataError, match=r"in.tfrecord"):
            preprocess(path, tmp_path / f"cache{skip}", CONFIG, progress=False, skip_corrupt=skip)
