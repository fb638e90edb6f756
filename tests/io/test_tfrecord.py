"""TFRecord framing: checksums, streaming read, atomic write, GZIP, offset index, shards, errors."""

from __future__ import annotations

import gzip
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from golfer.errors import DataError, RecordError
from golfer.io import (
    ReadStats,
    RecordIndex,
    TFRecordWriter,
    detect_compression,
    expand_paths,
    iter_records,
    iter_records_many,
    masked_crc32c,
    read_record_at,
    record_offsets,
    write_records,
)
from golfer.io.tfrecord import FOOTER_BYTES, HEADER_BYTES, frame_record

RECORDS = [b"", b"a", b"hello world", bytes(range(256)) * 5]
_fs_settings = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _write(path: Path, records: list[bytes], compression: str | None = None) -> Path:
    write_records(path, records, compression=compression)  # type: ignore[arg-type]
    return path


def test_crc32c_known_value_and_mask() -> None:
    # CRC-32C check value of "123456789" is 0xE3069283 (RFC 3720, B.4); the mask rotates right
    # by 15 and adds 0xA282EAD8.
    crc = 0xE3069283
    expected = (((crc >> 15) | (crc << 17)) + 0xA282EAD8) & 0xFFFFFFFF
    assert masked_crc32c(b"123456789") == expected


def test_frame_layout() -> None:
    framed = frame_record(b"abc")
    assert len(framed) == HEADER_BYTES + 3 + FOOTER_BYTES
    assert struct.unpack("<Q", framed[:8]) == (3,)
    assert struct.unpack("<I", framed[8:12]) == (masked_crc32c(framed[:8]),)
    assert framed[12:15] == b"abc"
    assert struct.unpack("<I", framed[15:]) == (masked_crc32c(b"abc"),)


@pytest.mark.parametrize("compression", [None, "gzip"])
def test_write_read_round_trip(tmp_path: Path, compression: str | None) -> None:
    path = _write(tmp_path / "r.tfrecord", RECORDS, compression)
    assert detect_compression(path) == compression
    assert list(iter_records(path)) == RECORDS
    if compression == "gzip":
        with gzip.open(path, "rb") as f:
            assert f.read() == b"".join(map(frame_record, RECORDS))


def test_gzip_output_is_deterministic(tmp_path: Path) -> None:
    a = _write(tmp_path / "a.tfrecord.gz", RECORDS, "gzip").read_bytes()
    b = _write(tmp_path / "b.tfrecord.gz", RECORDS, "gzip").read_bytes()
    assert a == b


def test_plain_file_starting_with_gzip_magic_is_plain(tmp_path: Path) -> None:
    # A record of 0x8b1f bytes has a length field starting with the gzip magic.
    data = b"x" * 0x8B1F
    path = _write(tmp_path / "magic.tfrecord", [data])
    assert path.read_bytes()[:2] == b"\x1f\x8b"
    assert detect_compression(path) is None
    assert list(iter_records(path)) == [data]


def test_writer_is_atomic(tmp_path: Path) -> None:
    path = tmp_path / "out.tfrecord"
    _write(path, [b"old"])
    with pytest.raises(RuntimeError), TFRecordWriter(path) as writer:
        writer.write(b"new")
        raise RuntimeError("interrupted")
    assert list(iter_records(path)) == [b"old"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.tfrecord"]


def test_writer_needs_existing_directory(tmp_path: Path) -> None:
    with pytest.raises(DataError, match="does not exist"):
        TFRecordWriter(tmp_path / "missing" / "x.tfrecord")


def test_missing_empty_and_directory(tmp_path: Path) -> None:
    with pytest.raises(RecordError, match="no such file") as info:
        list(iter_records(tmp_path / "nope.tfrecord"))
    assert info.value.index is None and info.value.path.endswith("nope.tfrecord")
    empty = tmp_path / "empty.tfrecord"
    empty.write_bytes(b"")
    with pytest.raises(RecordError, match="empty file"):
        list(iter_records(empty))
    assert list(iter_records(empty, allow_empty=True)) == []
    with pytest.raises(RecordError, match="directory"):
        list(iter_records(tmp_path))
    gz = _write(tmp_path / "empty.gz", [], "gzip")
    with pytest.raises(RecordError, match="no records"):
        list(iter_records(gz))


def test_corrupted_data_checksum_names_record(tmp_path: Path) -> None:
    path = _write(tmp_path / "r.tfrecord", [b"first", b"second", b"third"])
    raw = bytearray(path.read_bytes())
    second = len(frame_record(b"first")) + HEADER_BYTES
    raw[second] ^= 0xFF
    path.write_bytes(bytes(raw))
    with pytest.raises(RecordError, match="data checksum") as info:
        list(iter_records(path))
    assert info.value.index == 1
    assert f"{path}, record 1" in str(info.value)
    stats = ReadStats()
    assert list(iter_records(path, skip_corrupt=True, stats=stats)) == [b"first", b"third"]
    assert (stats.records, stats.skipped) == (2, 1)
    assert "record 1" in stats.messages[0]


def test_corrupted_length_checksum_resyncs(tmp_path: Path) -> None:
    records = [b"first", b"second" * 1000, b"third", b"fourth"]
    path = _write(tmp_path / "r.tfrecord", records)
    raw = bytearray(path.read_bytes())
    raw[len(frame_record(records[0])) + 5] ^= 0x01  # a huge length, its checksum fails
    path.write_bytes(bytes(raw))
    with pytest.raises(RecordError, match="length checksum") as info:
        list(iter_records(path))
    assert info.value.index == 1
    stats = ReadStats()
    got = list(iter_records(path, skip_corrupt=True, stats=stats))
    assert got == [records[0], records[2], records[3]]
    assert stats.skipped == 1
    # Shards see the same resync, so they still split without repeats.
    shards = [
        list(iter_records(path, skip_corrupt=True, shard_index=k, num_shards=2)) for k in range(2)
    ]
    assert shards == [[records[0], records[2]], [records[3]]]
    gz = tmp_path / "r.gz"
    gz.write_bytes(gzip.compress(bytes(raw), mtime=0))
    assert list(iter_records(gz, skip_corrupt=True)) == [records[0]]  # a gzip stream ends there


def test_not_a_tfrecord_file(tmp_path: Path) -> None:
    path = tmp_path / "notes.txt"
    path.write_text("just some text that is long enough for a header")
    with pytest.raises(RecordError, match=r"record 0: corrupted length checksum \(not a TFRecord"):
        list(iter_records(path))


@pytest.mark.parametrize("cut", [1, HEADER_BYTES - 1, HEADER_BYTES + 2, -1])
def test_truncated_record(tmp_path: Path, cut: int) -> None:
    path = _write(tmp_path / "r.tfrecord", [b"first", b"second"])
    first = len(frame_record(b"first"))
    raw = path.read_bytes()
    path.write_bytes(raw[: first + cut] if cut > 0 else raw[:cut])
    with pytest.raises(RecordError, match="truncated") as info:
        list(iter_records(path))
    assert info.value.index == 1
    stats = ReadStats()
    assert list(iter_records(path, skip_corrupt=True, stats=stats)) == [b"first"]
    assert stats.skipped == 1


def test_truncated_gzip(tmp_path: Path) -> None:
    path = _write(tmp_path / "r.gz", [b"x" * 1000, b"y" * 1000], "gzip")
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) - 30])
    with pytest.raises(RecordError):
        list(iter_records(path))


def test_record_index_and_random_access(tmp_path: Path) -> None:
    path = _write(tmp_path / "r.tfrecord", RECORDS)
    index = RecordIndex.build(path)
    sizes = [len(frame_record(r)) for r in RECORDS]
    assert index.offsets.tolist() == np.cumsum([0, *sizes[:-1]]).tolist()
    assert index.lengths.tolist() == [len(r) for r in RECORDS]
    assert record_offsets(path).tolist() == index.offsets.tolist()
    assert [index.read(i) for i in range(len(index))] == RECORDS
    assert read_record_at(path, int(index.offsets[2])) == RECORDS[2]
    with pytest.raises(RecordError, match="no such record"):
        index.read(len(RECORDS))
    with pytest.raises(RecordError, match="offset 3"):
        read_record_at(path, 3)
    gz = _write(tmp_path / "r.gz", RECORDS, "gzip")
    with pytest.raises(DataError, match="GZIP"):
        RecordIndex.build(gz)


@pytest.mark.parametrize("compression", [None, "gzip"])
@pytest.mark.parametrize("num_shards", [1, 2, 3, 7])
def test_shards_are_disjoint_and_complete(
    tmp_path: Path, compression: str | None, num_shards: int
) -> None:
    records = [str(i).encode() for i in range(10)]
    path = _write(tmp_path / "r.tfrecord", records, compression)
    shards = [
        list(iter_records(path, shard_index=k, num_shards=num_shards)) for k in range(num_shards)
    ]
    assert sorted(r for shard in shards for r in shard) == sorted(records)
    assert sum(len(s) for s in shards) == len(records)
    if compression is None:
        index = RecordIndex.build(path)
        by_index = [
            [index.read(int(i)) for i in index.shard(k, num_shards)] for k in range(num_shards)
        ]
        assert by_index == shards


def test_shards_across_files_use_a_global_index(tmp_path: Path) -> None:
    a = _write(tmp_path / "a.tfrecord", [b"a0", b"a1", b"a2"])
    b = _write(tmp_path / "b.tfrecord", [b"b0", b"b1"])
    got = [
        [(p.name, i, d) for p, i, d in iter_records_many([a, b], shard_index=k, num_shards=2)]
        for k in range(2)
    ]
    assert got[0] == [("a.tfrecord", 0, b"a0"), ("a.tfrecord", 2, b"a2"), ("b.tfrecord", 1, b"b1")]
    assert got[1] == [("a.tfrecord", 1, b"a1"), ("b.tfrecord", 0, b"b0")]
    with pytest.raises(DataError, match="shard_index"):
        list(iter_records_many([a], shard_index=2, num_shards=2))


def test_expand_paths(tmp_path: Path) -> None:
    a = _write(tmp_path / "a.tfrecord", [b"1"])
    b = _write(tmp_path / "b.tfrecord", [b"2"])
    (tmp_path / ".hidden").write_bytes(b"")
    assert expand_paths(tmp_path) == [a, b]
    assert expand_paths(str(tmp_path / "*.tfrecord")) == [a, b]
    assert expand_paths([b, a]) == [b, a]
    with pytest.raises(DataError, match="no files match"):
        expand_paths(str(tmp_path / "*.nothing"))
    empty_dir = tmp_path / "empty"
    empty_dir.mkdir()
    with pytest.raises(RecordError, match="no record files"):
        expand_paths(empty_dir)
    with pytest.raises(DataError, match="no input"):
        expand_paths([])


# --- properties ------------------------------------------------------------------------------

record_lists = st.lists(st.binary(max_size=300), max_size=6)


@_fs_settings
@given(records=record_lists, gz=st.booleans())
def test_property_round_trip(tmp_path: Path, records: list[bytes], gz: bool) -> None:
    path = _write(tmp_path / "p.tfrecord", records, "gzip" if gz else None)
    assert list(iter_records(path, allow_empty=True)) == records


@_fs_settings
@given(records=st.lists(st.binary(max_size=200), min_size=1, max_size=5), data=st.data())
def test_property_any_single_byte_change_is_detected(
    tmp_path: Path, records: list[bytes], data: st.DataObject
) -> None:
    raw = bytearray(b"".join(map(frame_record, records)))
    position = data.draw(st.integers(0, len(raw) - 1))
    raw[position] ^= data.draw(st.integers(1, 255))
    path = tmp_path / "c.tfrecord"
    path.write_bytes(bytes(raw))
    # CRC-32C catches every error burst up to 32 bits, so one changed byte never goes unnoticed.
    with pytest.raises(RecordError):
        list(iter_records(path))
    stats = ReadStats()
    kept = list(iter_records(path, skip_corrupt=True, stats=stats))
    # Exactly the record holding the changed byte is lost, wherever the byte is.
    hit = int(
        np.searchsorted(np.cumsum([len(frame_record(r)) for r in records]), position, "right")
    )
    assert stats.skipped == 1
    assert kept == records[:hit] + records[hit + 1 :]


@_fs_settings
@given(records=st.lists(st.binary(max_size=100), min_size=1, max_size=5), data=st.data())
def test_property_truncation(tmp_path: Path, records: list[bytes], data: st.DataObject) -> None:
    framed = [frame_record(r) for r in records]
    raw = b"".join(framed)
    cut = data.draw(st.integers(1, len(raw) - 1))
    path = tmp_path / "t.tfrecord"
    path.write_bytes(raw[:cut])
    boundaries = np.cumsum([len(f) for f in framed]).tolist()
    if cut in boundaries:
        assert list(iter_records(path)) == records[: boundaries.index(cut) + 1]
    else:
        with pytest.raises(RecordError, match="truncated"):
            list(iter_records(path))


@_fs_settings
@given(blob=st.binary(min_size=1, max_size=400))
def test_property_random_bytes_raise_only_record_errors(tmp_path: Path, blob: bytes) -> None:
    path = tmp_path / "r.bin"
    path.write_bytes(blob)
    try:
        records = list(iter_records(path))
    except RecordError:
        return
    # Random bytes that do frame correctly must re-frame to the same file.
    assert b"".join(map(frame_record, records)) == blob


@pytest.mark.parametrize("gz", [False, True])
def test_a_huge_length_with_a_valid_checksum_is_a_record_error(tmp_path: Path, gz: bool) -> None:
    # Issue 17 (9): a length field of 2**62 whose own CRC is right made the reader allocate it.
    good = frame_record(b"first")
    length = struct.pack("<Q", 1 << 62)
    bad = length + struct.pack("<I", masked_crc32c(length)) + b"x" * 40
    raw = good + bad + frame_record(b"third")
    path = tmp_path / "huge.tfrecord"
    path.write_bytes(gzip.compress(raw) if gz else raw)
    with pytest.raises(RecordError, match=r"record 1: truncated record"):
        list(iter_records(path))
    stats = ReadStats()
    got = list(iter_records(path, skip_corrupt=True, stats=stats))
    assert got[0] == b"first" and stats.skipped == 1
    if not gz:  # a plain file is searched for the next intact record
        assert got == [b"first", b"third"]


def test_literal_paths_with_glob_characters(tmp_path: Path) -> None:
    # Issue 17 (12): "run[1].tfrecord" was taken as a glob and "matched no files".
    literal = _write(tmp_path / "run[1].tfrecord", [b"a"])
    assert expand_paths(str(literal)) == [literal]
    folder = tmp_path / "data[2]"
    folder.mkdir()
    inside = _write(folder / "x.tfrecord", [b"b"])
    assert expand_paths(str(folder)) == [inside]
    assert expand_paths(str(tmp_path / "run*.tfrecord")) == [literal]
