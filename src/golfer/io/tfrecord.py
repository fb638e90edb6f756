"""TFRecord framing without TensorFlow: streaming reader, atomic writer, offset index, shards.

A TFRecord file is a sequence of records, each framed as::

    uint64 length (little endian)
    uint32 masked CRC-32C of the 8 length bytes
    bytes  data[length]
    uint32 masked CRC-32C of data

Both checksums are verified on read. Files may be plain or GZIP-compressed (the whole file is one
gzip stream, as TensorFlow writes it); compression is detected from the content. Reading streams
record by record, so memory stays at one record whatever the shard size.
"""

from __future__ import annotations

import gzip
import logging
import os
import struct
import zlib
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from types import TracebackType
from typing import BinaryIO, Literal

import google_crc32c
import numpy as np

from golfer.atomic import check_writable_target, commit_temporary, create_temporary
from golfer.errors import DataError, RecordError

log = logging.getLogger(__name__)

Compression = Literal["gzip"] | None
"""``None`` for plain files, ``"gzip"`` for GZIP files."""

_HEADER = struct.Struct("<QI")
_FOOTER = struct.Struct("<I")
HEADER_BYTES = _HEADER.size
"""Bytes of a record's length field plus its checksum (12)."""
FOOTER_BYTES = _FOOTER.size
"""Bytes of a record's data checksum (4)."""
_MASK_DELTA = 0xA282EAD8
DATA_CHECKSUM_ERROR = "corrupted data checksum"
_RESYNC_CHUNK = 1 << 20
_READ_CHUNK = 1 << 24
"""Bytes read at a time from a GZIP stream, whose uncompressed size is unknown in advance."""
_GZIP_MAGIC = b"\x1f\x8b"


def masked_crc32c(data: bytes | memoryview) -> int:
    """The TFRecord checksum: CRC-32C, rotated right by 15 bits plus a constant (mod 2**32).

    The masking keeps a CRC of data that itself contains CRCs from being degenerate.
    """
    crc = google_crc32c.value(bytes(data))
    return (((crc >> 15) | (crc << 17)) + _MASK_DELTA) & 0xFFFFFFFF


def frame_record(data: bytes) -> bytes:
    """``data`` framed as one TFRecord (header, data, footer)."""
    length = struct.pack("<Q", len(data))
    return (
        length + struct.pack("<I", masked_crc32c(length)) + data + _FOOTER.pack(masked_crc32c(data))
    )


@dataclass
class ReadStats:
    """What a read has seen so far; pass one in to learn how many records were skipped.

    Attributes:
        records: records read successfully.
        skipped: corrupt records skipped (with ``skip_corrupt``).
        messages: one line per skipped record naming the file and record index.
    """

    records: int = 0
    skipped: int = 0
    messages: list[str] = field(default_factory=list)

    def skip(self, error: RecordError) -> None:
        self.skipped += 1
        self.messages.append(str(error))
        log.warning("skipping corrupt record: %s", error)


def _check_file(path: Path) -> int:
    """Size of ``path`` in bytes; :class:`RecordError` if it is missing or not a file."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise RecordError(path, None, "no such file") from None
    except OSError as exc:
        raise RecordError(path, None, f"cannot read: {exc.strerror or exc}") from None
    if path.is_dir():
        raise RecordError(path, None, "is a directory, not a TFRecord file")
    return st.st_size


def detect_compression(path: str | Path) -> Compression:
    """``"gzip"`` if ``path`` is a GZIP file, ``None`` for a plain TFRecord file.

    A plain file whose first length field happens to begin with the gzip magic bytes is told
    apart by its length checksum, so detection does not depend on the file name.
    """
    path = Path(path)
    _check_file(path)
    with open(path, "rb") as f:
        head = f.read(HEADER_BYTES)
    if not head.startswith(_GZIP_MAGIC):
        return None
    if len(head) == HEADER_BYTES:
        _, crc = _HEADER.unpack(head)
        if crc == masked_crc32c(head[:8]):
            return None
    return "gzip"


def _open_stream(path: Path, compression: Compression | Literal["auto"]) -> BinaryIO:
    if compression == "auto":
        compression = detect_compression(path)
    raw = open(path, "rb")  # closed by the caller, through the returned stream
    if compression == "gzip":
        return gzip.GzipFile(fileobj=raw, mode="rb")  # type: ignore[return-value]
    if compression is not None:
        raw.close()
        raise DataError(f"unknown compression {compression!r} (use None or 'gzip')")
    return raw


class _Reader:
    """Reads framed records one at a time from a stream, checking both checksums."""

    def __init__(self, path: Path, stream: BinaryIO) -> None:
        self.path = path
        self.stream = stream
        self.index = 0
        # A length field can claim anything up to 2**64: a plain file bounds it by its size.
        self.size = None if isinstance(stream, gzip.GzipFile) else os.fstat(stream.fileno()).st_size

    def _read_exact(self, n: int, what: str) -> bytes:
        if self.size is not None and self.stream.tell() + n > self.size:
            left = self.size - self.stream.tell()
            raise RecordError(
                self.path,
                self.index,
                f"truncated record: {what} needs {n} bytes, the file has {left} left",
            )
        try:
            if self.size is not None or n <= _READ_CHUNK:
                data = self.stream.read(n)
            else:
                # Read a GZIP stream in chunks, so that a huge length ends as "truncated" at
                # the stream's end instead of allocating the claimed size at once.
                parts = []
                left = n
                while left:
                    part = self.stream.read(min(left, _READ_CHUNK))
                    if not part:
                        break
                    parts.append(part)
                    left -= len(part)
                data = b"".join(parts)
        except (OSError, EOFError, zlib.error) as exc:
            raise RecordError(self.path, self.index, f"cannot read {what}: {exc}") from None
        except (MemoryError, OverflowError):
            raise RecordError(
                self.path, self.index, f"{what} of {n} bytes does not fit in memory"
            ) from None
        if len(data) != n:
            raise RecordError(
                self.path, self.index, f"truncated record: {what} has {len(data)} of {n} bytes"
            )
        return data

    def read_header(self) -> int | None:
        """Length of the next record, or ``None`` at a clean end of file."""
        try:
            head = self.stream.read(HEADER_BYTES)
        except (OSError, EOFError, zlib.error) as exc:
            raise RecordError(self.path, self.index, f"cannot read header: {exc}") from None
        if not head:
            return None
        if len(head) != HEADER_BYTES:
            raise RecordError(
                self.path,
                self.index,
                f"truncated record: header has {len(head)} of {HEADER_BYTES} bytes",
            )
        length, crc = _HEADER.unpack(head)
        if crc != masked_crc32c(head[:8]):
            hint = " (not a TFRecord file?)" if self.index == 0 else ""
            raise RecordError(self.path, self.index, f"corrupted length checksum{hint}")
        return int(length)

    def read_body(self, length: int, verify: bool = True) -> bytes:
        data = self._read_exact(length, "data")
        (crc,) = _FOOTER.unpack(self._read_exact(FOOTER_BYTES, "data checksum"))
        if verify and crc != masked_crc32c(data):
            raise RecordError(self.path, self.index, DATA_CHECKSUM_ERROR)
        return data

    @property
    def seekable(self) -> bool:
        return not isinstance(self.stream, gzip.GzipFile)

    def resync(self, after: int) -> bool:
        """Move to the first whole, intact record starting after byte ``after`` (plain files).

        A candidate must pass both checksums, so a false match inside record data is as likely
        as a random 64-bit collision. Scans in chunks, filtering candidates with numpy (records
        are shorter than 4 GiB, so the high half of a length field is zero).
        Returns ``False`` when no further record exists.
        """
        f = self.stream
        size = os.fstat(f.fileno()).st_size
        pos = after + 1
        while pos + HEADER_BYTES + FOOTER_BYTES <= size:
            f.seek(pos)
            buf = f.read(_RESYNC_CHUNK + HEADER_BYTES - 1)
            n = len(buf) - HEADER_BYTES + 1
            if n <= 0:
                break
            zero = np.frombuffer(buf, np.uint8) == 0
            candidates = zero[4 : 4 + n] & zero[5 : 5 + n] & zero[6 : 6 + n] & zero[7 : 7 + n]
            for i in np.flatnonzero(candidates).tolist():
                length, crc = _HEADER.unpack_from(buf, i)
                start = pos + i
                if crc != masked_crc32c(buf[i : i + 8]):
                    continue
                if start + HEADER_BYTES + length + FOOTER_BYTES > size:
                    continue
                f.seek(start + HEADER_BYTES)
                data = f.read(length)
                (data_crc,) = _FOOTER.unpack(f.read(FOOTER_BYTES))
                if data_crc == masked_crc32c(data):
                    f.seek(start)
                    return True
            pos += n
        f.seek(size)
        return False

    def skip_body(self, length: int) -> None:
        if isinstance(self.stream, gzip.GzipFile):
            self._read_exact(length + FOOTER_BYTES, "data")
            return
        pos = self.stream.tell() + length + FOOTER_BYTES
        if pos > os.fstat(self.stream.fileno()).st_size:
            raise RecordError(self.path, self.index, "truncated record: data ends early")
        self.stream.seek(pos)


@dataclass(frozen=True)
class _FilePlan:
    """How to read one file: its place in the global record numbering, the shard to yield and
    what to do with bad records."""

    path: Path
    compression: Compression | Literal["auto"]
    skip_corrupt: bool
    stats: ReadStats
    first_global_index: int = 0
    shard_index: int = 0
    num_shards: int = 1
    allow_empty: bool = False

    def in_shard(self, index: int) -> bool:
        return (self.first_global_index + index) % self.num_shards == self.shard_index

    def skip_or_raise(self, error: RecordError) -> None:
        if not self.skip_corrupt:
            raise error
        self.stats.skip(error)


@dataclass
class _FileCount:
    """Records framed in a file so far (read or skipped): the next file's first global index."""

    records: int = 0


class _Next(Enum):
    """What reading one record gave, when it gave no data to yield."""

    END = "end"  # the file ends here
    SKIPPED = "skipped"  # outside the shard, or corrupt and skipped
    LOST = "lost"  # framing lost and no intact record after it: the rest is unreadable


def _next_record(plan: _FilePlan, reader: _Reader) -> bytes | _Next:
    """Read record ``reader.index``: its data, if it is intact and in the shard."""
    start = reader.stream.tell() if reader.seekable else 0
    try:
        length = reader.read_header()
        if length is None:
            return _Next.END
        if not plan.in_shard(reader.index):
            reader.skip_body(length)
            return _Next.SKIPPED
        try:
            return reader.read_body(length)
        except RecordError as exc:
            # The length was sound, so the next record can still be found.
            if not plan.skip_corrupt or not exc.reason.startswith(DATA_CHECKSUM_ERROR):
                raise
            plan.stats.skip(exc)
            return _Next.SKIPPED
    except RecordError as exc:
        plan.skip_or_raise(exc)
        # Past a bad length the framing is lost: look for the next intact record (plain
        # files); a GZIP stream cannot be searched, so it ends there.
        if not reader.seekable or not reader.resync(start):
            return _Next.LOST
        return _Next.SKIPPED


def _file_records(plan: _FilePlan, count: _FileCount) -> Iterator[tuple[int, bytes]]:
    """``(record_index, data)`` of one file's records whose global index falls in the shard.

    ``count.records`` ends up as the number of records framed in the file (read or skipped).
    """
    size = _check_file(plan.path)
    if size == 0:
        if not plan.allow_empty:
            plan.skip_or_raise(RecordError(plan.path, None, "empty file (no records)"))
        return
    with _open_stream(plan.path, plan.compression) as stream:
        reader = _Reader(plan.path, stream)
        while True:
            count.records = reader.index
            got = _next_record(plan, reader)
            if got is _Next.END:
                break
            if got is _Next.LOST:
                return
            if isinstance(got, bytes):
                plan.stats.records += 1
                yield reader.index, got
            reader.index += 1
        count.records = reader.index
        if reader.index == 0 and not plan.allow_empty:
            plan.skip_or_raise(
                RecordError(plan.path, None, "no records (the file holds only an empty stream)")
            )


def _check_shard(shard_index: int, num_shards: int) -> None:
    if num_shards < 1 or not 0 <= shard_index < num_shards:
        raise DataError(f"shard_index {shard_index} outside [0, {num_shards})")


def iter_records(
    path: str | Path,
    *,
    compression: Compression | Literal["auto"] = "auto",
    skip_corrupt: bool = False,
    stats: ReadStats | None = None,
    shard_index: int = 0,
    num_shards: int = 1,
    allow_empty: bool = False,
) -> Iterator[bytes]:
    """Stream the records of one TFRecord file.

    Args:
        path: the file.
        compression: ``"auto"`` (detect), ``None`` or ``"gzip"``.
        skip_corrupt: skip a bad record with a logged warning, counting it in ``stats``, instead
            of raising, and go on with the next intact record. After a bad length (whose
            checksum fails), the next record is found by a scan (plain files; a GZIP file ends
            there), and the records after it are numbered as if only one had been lost.
        stats: filled with counts as records are read.
        shard_index, num_shards: yield only records ``i`` with ``i % num_shards == shard_index``;
            the other records are skipped by seeking (plain files) without reading their data,
            so several workers can split one file without repeats.
        allow_empty: accept a file without records (else :class:`RecordError`).

    Raises:
        RecordError: missing, empty, truncated or corrupted file, naming the file and record.
    """
    _check_shard(shard_index, num_shards)
    plan = _FilePlan(
        Path(path),
        compression=compression,
        skip_corrupt=skip_corrupt,
        stats=stats if stats is not None else ReadStats(),
        shard_index=shard_index,
        num_shards=num_shards,
        allow_empty=allow_empty,
    )
    for _, data in _file_records(plan, _FileCount()):
        yield data


def iter_records_many(
    paths: Sequence[Path],
    *,
    skip_corrupt: bool = False,
    stats: ReadStats | None = None,
    shard_index: int = 0,
    num_shards: int = 1,
) -> Iterator[tuple[Path, int, bytes]]:
    """``(path, record_index, data)`` over several files, split into shards by a global index.

    Records are numbered across all files in order; shard ``shard_index`` gets every
    ``num_shards``-th of them, so shards are disjoint and together cover everything even when
    files hold different numbers of records.
    """
    _check_shard(shard_index, num_shards)
    stats = stats if stats is not None else ReadStats()
    seen = 0
    for path in paths:
        plan = _FilePlan(
            path,
            compression="auto",
            skip_corrupt=skip_corrupt,
            stats=stats,
            first_global_index=seen,
            shard_index=shard_index,
            num_shards=num_shards,
        )
        count = _FileCount()
        for index, data in _file_records(plan, count):
            yield path, index, data
        seen += count.records


@dataclass(frozen=True)
class RecordIndex:
    """Where each record of a plain TFRecord file starts, for random access and splitting.

    Attributes:
        path: the file.
        offsets: (R,) int64 byte offset of each record's header.
        lengths: (R,) int64 data bytes of each record.
    """

    path: Path
    offsets: np.ndarray
    lengths: np.ndarray

    @classmethod
    def build(cls, path: str | Path) -> RecordIndex:
        """Index ``path`` by reading only the record headers (length checksums are verified).

        GZIP files cannot be indexed (a gzip stream has no random access): :class:`DataError`.
        """
        path = Path(path)
        size = _check_file(path)
        if size == 0:
            raise RecordError(path, None, "empty file (no records)")
        if detect_compression(path) == "gzip":
            raise DataError(
                f"{path}: GZIP files cannot be indexed for random access; "
                "split them with iter_records(..., shard_index=, num_shards=) instead"
            )
        offsets: list[int] = []
        lengths: list[int] = []
        with open(path, "rb") as f:
            reader = _Reader(path, f)
            while True:
                pos = f.tell()
                length = reader.read_header()
                if length is None:
                    break
                reader.skip_body(length)
                offsets.append(pos)
                lengths.append(length)
                reader.index += 1
        return cls(path, np.asarray(offsets, np.int64), np.asarray(lengths, np.int64))

    def __len__(self) -> int:
        return int(self.offsets.shape[0])

    def read(self, index: int, *, verify: bool = True) -> bytes:
        """The data of record ``index``."""
        if not 0 <= index < len(self):
            raise RecordError(self.path, index, f"no such record (the file has {len(self)})")
        return read_record_at(self.path, int(self.offsets[index]), index=index, verify=verify)

    def shard(self, shard_index: int, num_shards: int) -> np.ndarray:
        """(R_shard,) int64 record indices of one shard: every ``num_shards``-th record.

        The shards of ``0 .. num_shards - 1`` are disjoint and together hold every record.
        """
        _check_shard(shard_index, num_shards)
        return np.arange(shard_index, len(self), num_shards, dtype=np.int64)


def record_offsets(path: str | Path) -> np.ndarray:
    """(R,) int64 byte offsets of the records of a plain TFRecord file."""
    return RecordIndex.build(path).offsets


def read_record_at(
    path: str | Path, offset: int, *, index: int | None = None, verify: bool = True
) -> bytes:
    """The data of the record whose header starts at byte ``offset`` of a plain file.

    ``index`` only names the record in error messages.
    """
    path = Path(path)
    _check_file(path)
    with open(path, "rb") as f:
        f.seek(offset)
        reader = _Reader(path, f)
        reader.index = index if index is not None else -1
        try:
            length = reader.read_header()
            if length is None:
                raise RecordError(path, index, f"no record at offset {offset} (end of file)")
            return reader.read_body(length, verify=verify)
        except RecordError as exc:
            raise RecordError(path, index, f"{exc.reason} (offset {offset})") from None


class TFRecordWriter:
    """Writes records to a TFRecord file atomically (temporary file, then rename on close).

    Use as a context manager; if the block raises, the temporary file is removed and ``path`` is
    left as it was. GZIP output carries no timestamp or name, so equal records give equal bytes.
    """

    def __init__(self, path: str | Path, *, compression: Compression = None) -> None:
        if compression not in (None, "gzip"):
            raise DataError(f"unknown compression {compression!r} (use None or 'gzip')")
        self.path = Path(path)
        self.compression = compression
        self.count = 0
        parent = self.path.parent
        check_writable_target(self.path)
        if not parent.is_dir():
            raise DataError(f"{self.path}: directory {parent} does not exist")
        fd, self._tmp = create_temporary(self.path)
        self._raw: BinaryIO = os.fdopen(fd, "wb")
        self._out: BinaryIO = self._raw
        if compression == "gzip":
            self._out = gzip.GzipFile(  # type: ignore[assignment]
                filename="", mode="wb", fileobj=self._raw, mtime=0
            )
        self._closed = False

    def write(self, data: bytes) -> None:
        """Append one record."""
        if self._closed:
            raise DataError(f"{self.path}: writer is closed")
        self._out.write(frame_record(data))
        self.count += 1

    def close(self) -> None:
        """Finish the file and move it into place."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._out is not self._raw:
                self._out.close()
            self._raw.flush()
            self._raw.close()
            commit_temporary(self._tmp, self.path)
        except BaseException:
            self._tmp.unlink(missing_ok=True)
            raise

    def abort(self) -> None:
        """Drop what was written; ``path`` is left untouched."""
        if self._closed:
            return
        self._closed = True
        try:
            self._raw.close()
        finally:
            self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> TFRecordWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def write_records(
    path: str | Path, records: Iterable[bytes], *, compression: Compression = None
) -> int:
    """Write ``records`` to ``path`` atomically; returns how many were written."""
    with TFRecordWriter(path, compression=compression) as writer:
        for data in records:
            writer.write(data)
    return writer.count


_GLOB_CHARS = frozenset("*?[")


def expand_paths(pattern_or_paths: str | Path | Sequence[str | Path]) -> list[Path]:
    """The files named by a path, a directory, a glob pattern, or a list of these, sorted per entry.

    A directory stands for the files directly in it (hidden files excluded). An entry that names
    an existing file or directory is taken literally, even with ``*?[`` in its name. Raises
    :class:`DataError` when an entry matches nothing, naming it.
    """
    entries: Sequence[str | Path]
    if isinstance(pattern_or_paths, (str, Path)):
        entries = [pattern_or_paths]
    else:
        entries = list(pattern_or_paths)
    if not entries:
        raise DataError("no input files given")
    out: list[Path] = []
    for entry in entries:
        text = os.path.expanduser(str(entry))
        # A path that exists is taken literally, even when it holds glob characters ("a[1].tfrecord").
        if any(c in _GLOB_CHARS for c in text) and not Path(text).exists():
            matches = sorted(_glob(text))
            files = [p for p in matches if p.is_file()]
            if not files:
                raise DataError(f"{entry}: no files match")
            out.extend(files)
            continue
        p = Path(text)
        if p.is_dir():
            files = sorted(c for c in p.iterdir() if c.is_file() and not c.name.startswith("."))
            if not files:
                raise RecordError(p, None, "directory holds no record files")
            out.extend(files)
        elif p.exists():
            out.append(p)
        else:
            raise RecordError(p, None, "no such file")
    return out


def _glob(pattern: str) -> list[Path]:
    import glob

    return [Path(p) for p in glob.glob(pattern, recursive=True)]


__all__ = [
    "FOOTER_BYTES",
    "HEADER_BYTES",
    "Compression",
    "ReadStats",
    "RecordIndex",
    "TFRecordWriter",
    "detect_compression",
    "expand_paths",
    "frame_record",
    "iter_records",
    "iter_records_many",
    "masked_crc32c",
    "read_record_at",
    "record_offsets",
    "write_records",
]
