"""Ragged arrays: rows, lengths, owners, selection and concatenation, worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from golfer.csr import RaggedArray, concatenate, offsets_from_counts
from golfer.errors import ShapeError


def _abc() -> RaggedArray:
    """Rows [10, 11], [], [12] of scalars."""
    return RaggedArray(np.array([0, 2, 2, 3], np.int64), np.array([10, 11, 12], np.int64))


def test_offsets_from_counts() -> None:
    off = offsets_from_counts([2, 0, 3])
    assert off.dtype == np.int64 and off.tolist() == [0, 2, 2, 5]
    assert offsets_from_counts([]).tolist() == [0]


def test_rows_lengths_and_owners() -> None:
    r = _abc()
    assert r.num_rows == len(r) == 3
    assert r[0].tolist() == [10, 11] and r[1].tolist() == [] and r[2].tolist() == [12]
    assert r[-1].tolist() == [12]
    assert [row.tolist() for row in r] == [[10, 11], [], [12]]
    assert r.lengths().tolist() == [2, 0, 1]
    assert r.row_index().tolist() == [0, 0, 2]
    with pytest.raises(IndexError, match="row 3 of a ragged array of 3 rows"):
        r[3]


def test_rows_of_arrays() -> None:
    r = RaggedArray.from_rows([[(0, 1), (2, 3)], [(4, 5)]], np.int64, (2,))
    assert r.offsets.tolist() == [0, 2, 3]
    assert r.values.shape == (3, 2) and r[1].tolist() == [[4, 5]]
    empty = RaggedArray.from_rows([[], []], np.int64, (4,))
    assert empty.offsets.tolist() == [0, 0, 0] and empty.values.shape == (0, 4)


def test_from_counts_empty_and_with_values() -> None:
    r = RaggedArray.from_counts([1, 2], np.array([1.0, 2.0, 3.0]))
    assert r.offsets.tolist() == [0, 1, 3] and r[1].tolist() == [2.0, 3.0]
    e = RaggedArray.empty(2, (3,), np.float64)
    assert (
        e.offsets.tolist() == [0, 0, 0]
        and e.values.shape == (0, 3)
        and e.values.dtype == np.float64
    )
    doubled = r.with_values(r.values * 2)
    assert doubled[1].tolist() == [4.0, 6.0] and doubled.offsets is r.offsets


def test_keep_rows_and_values() -> None:
    r = RaggedArray.from_rows([[1, 2], [3], [4, 5, 6]], np.int64)
    kept = r.keep(np.array([True, False, True]))
    assert kept.offsets.tolist() == [0, 2, 5] and kept.values.tolist() == [1, 2, 4, 5, 6]
    odd = r.keep(np.array([True, True, True]), r.values % 2 == 1)
    assert [row.tolist() for row in odd] == [[1], [3], [5]]
    both = r.keep(np.array([False, True, True]), r.values != 5)
    assert [row.tolist() for row in both] == [[3], [4, 6]]
    with pytest.raises(ShapeError, match="masks"):
        r.keep(np.array([True]))


def test_concatenate() -> None:
    a = RaggedArray.from_rows([[1], []], np.int64)
    b = RaggedArray.from_rows([[2, 3]], np.int64)
    c = concatenate([a, b])
    assert c.offsets.tolist() == [0, 1, 1, 3] and c.values.tolist() == [1, 2, 3]
    with pytest.raises(ShapeError, match="no parts"):
        concatenate([])


@pytest.mark.parametrize(
    ("offsets", "values", "message"),
    [
        (np.array([0, 2], np.int32), np.zeros(2), "offsets must be"),
        (np.zeros((2, 1), np.int64), np.zeros(0), "offsets must be"),
        (np.zeros(0, np.int64), np.zeros(0), "offsets must be"),
        (np.array([1, 2], np.int64), np.zeros(2), "rise from 0 to 2"),
        (np.array([0, 3], np.int64), np.zeros(2), "rise from 0 to 2"),
        (np.array([0, 2, 1, 2], np.int64), np.zeros(2), "rise from 0 to 2"),
        (np.array([0], np.int64), np.float64(0.0), "numpy arrays"),
        (np.array([0], np.int64), np.zeros(()), r"first \(value\) axis"),
    ],
)
def test_inconsistent_offsets_are_shape_errors(
    offsets: np.ndarray, values: np.ndarray, message: str
) -> None:
    with pytest.raises(ShapeError, match=message):
        RaggedArray(offsets, values)
