"""Reading and writing files of WOMD ``Scenario`` records as typed scenarios.

Reading also takes WOMD's tf.Example records (:mod:`golfer.io.tf_example`), record by record, so
a dataset's ``scenario`` and ``tf_example`` files read alike; writing writes ``Scenario``
records.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

from golfer.errors import DataError, RecordError
from golfer.io.convert import parse_scenario, scenario_to_bytes
from golfer.io.tf_example import is_tf_example, parse_tf_example
from golfer.io.tfrecord import (
    Compression,
    ReadStats,
    expand_paths,
    iter_records_many,
    write_records,
)
from golfer.scenario import Scenario


def parse_record(data: bytes) -> Scenario:
    """The typed scenario of one ``Scenario`` or WOMD tf.Example record.

    Raises:
        DataError: neither (the ``Scenario`` parser's message, unless the bytes are a
            tf.Example, whose own problem is named then).
    """
    try:
        return parse_scenario(data)
    except DataError:
        if not is_tf_example(data):
            raise
    return parse_tf_example(data)


def iter_scenario_records(
    paths_or_glob: str | Path | Sequence[str | Path],
    *,
    skip_corrupt: bool = False,
    stats: ReadStats | None = None,
    shard_index: int = 0,
    num_shards: int = 1,
) -> Iterator[tuple[Path, int, Scenario]]:
    """Like :func:`read_scenarios`, with each scenario's file and record index."""
    paths = expand_paths(paths_or_glob)
    stats = stats if stats is not None else ReadStats()
    for path, index, data in iter_records_many(
        paths,
        skip_corrupt=skip_corrupt,
        stats=stats,
        shard_index=shard_index,
        num_shards=num_shards,
    ):
        try:
            scenario = parse_record(data)
        except DataError as exc:
            error = RecordError(path, index, str(exc))
            if not skip_corrupt:
                raise error from None
            stats.records -= 1
            stats.skip(error)
            continue
        yield path, index, scenario


def read_scenarios(
    paths_or_glob: str | Path | Sequence[str | Path],
    *,
    skip_corrupt: bool = False,
    stats: ReadStats | None = None,
    shard_index: int = 0,
    num_shards: int = 1,
) -> Iterator[Scenario]:
    """Stream the scenarios of one or more TFRecord files (plain or GZIP), in file order: records
    of ``Scenario`` protos or of WOMD tf.Examples (:func:`parse_record`).

    Args:
        paths_or_glob: a file, a directory, a glob pattern, or a list of these
            (see :func:`~golfer.io.expand_paths`).
        skip_corrupt: skip corrupt records and records that are not Scenarios, with a logged
            warning, counting them in ``stats``.
        stats: filled with counts as records are read.
        shard_index, num_shards: read only every ``num_shards``-th record, counted across all
            files; shards are disjoint and together cover every record (DDP ranks, machines).

    Raises:
        DataError: nothing matches ``paths_or_glob``.
        RecordError: a bad file or record, naming both (unless ``skip_corrupt``).
    """
    for _, _, scenario in iter_scenario_records(
        paths_or_glob,
        skip_corrupt=skip_corrupt,
        stats=stats,
        shard_index=shard_index,
        num_shards=num_shards,
    ):
        yield scenario


def write_scenarios(
    path: str | Path, scenarios: Iterable[Scenario], *, compression: Compression = None
) -> int:
    """Write ``scenarios`` as a TFRecord file of ``Scenario`` records, atomically.

    Returns:
        the number of scenarios written.
    """
    return write_records(path, map(scenario_to_bytes, scenarios), compression=compression)
