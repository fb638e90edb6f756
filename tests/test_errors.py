"""Errors carry their context and survive pickling (worker processes send them back)."""

from __future__ import annotations

import pickle

from golfer.errors import ConfigError, GolferError, RecordError, ShapeError


def test_record_error_names_file_and_record() -> None:
    err = RecordError("a.tfrecord", 3, "bad data CRC")
    assert str(err) == "a.tfrecord, record 3: bad data CRC"
    assert str(RecordError("a.tfrecord", None, "empty file")) == "a.tfrecord: empty file"
    assert isinstance(err, GolferError) and isinstance(err, ValueError)


def test_errors_pickle_round_trip() -> None:
    err = pickle.loads(pickle.dumps(RecordError("a.tfrecord", 3, "truncated")))
    assert isinstance(err, RecordError)
    assert (err.path, err.index, err.reason) == ("a.tfrecord", 3, "truncated")
    assert str(err) == "a.tfrecord, record 3: truncated"
    cfg = pickle.loads(pickle.dumps(ConfigError("model.x: bad")))
    assert isinstance(cfg, ConfigError) and str(cfg) == "model.x: bad"


def test_a_shape_error_is_a_bug_not_a_user_error() -> None:
    # The CLI prints GolferErrors as one line; a ShapeError must show its traceback instead.
    assert not isinstance(ShapeError("batch.x: expected shape (2,)"), GolferError)
    assert isinstance(ShapeError("batch.x"), ValueError)
