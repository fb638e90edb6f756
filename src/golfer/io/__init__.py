"""WOMD file I/O without TensorFlow: TFRecord framing, golfer's own protos, Scenario conversion.

Reading streams record by record; writing is atomic. See :mod:`golfer.io.tfrecord` for the
framing (plain and GZIP, offset index, shards), :mod:`golfer.io.convert` for the conversion
between the ``Scenario`` protobuf and :class:`golfer.scenario.Scenario`, and
:mod:`golfer.io.tf_example` for reading WOMD's tf.Example records.
"""

from golfer.io.convert import (
    parse_scenario,
    scenario_from_proto,
    scenario_to_bytes,
    scenario_to_proto,
)
from golfer.io.scenario_files import (
    iter_scenario_records,
    parse_record,
    read_scenarios,
    write_scenarios,
)
from golfer.io.tf_example import is_tf_example, parse_tf_example
from golfer.io.tfrecord import (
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

__all__ = [
    "ReadStats",
    "RecordIndex",
    "TFRecordWriter",
    "detect_compression",
    "expand_paths",
    "is_tf_example",
    "iter_records",
    "iter_records_many",
    "iter_scenario_records",
    "masked_crc32c",
    "parse_record",
    "parse_scenario",
    "parse_tf_example",
    "read_record_at",
    "read_scenarios",
    "record_offsets",
    "scenario_from_proto",
    "scenario_to_bytes",
    "scenario_to_proto",
    "write_records",
    "write_scenarios",
]
