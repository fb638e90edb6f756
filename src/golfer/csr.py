"""Ragged arrays stored flat: the compressed-sparse-row ("CSR") layout of map features.

A :class:`RaggedArray` holds R rows of varying length in one values array and R + 1 offsets:
row ``r`` is ``values[offsets[r]:offsets[r + 1]]``. No Python object exists per row or per
value, so a map of ten thousand features and a million points is a handful of numpy arrays.

Shapes use the project legend plus R rows and V values of all rows together; a value may itself
be an array (a point ``(3,)``, a boundary row ``(4,)``): ``values`` is then ``(V, ...)``.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from golfer.errors import ShapeError


def offsets_from_counts(counts: np.ndarray | Sequence[int]) -> np.ndarray:
    """(R + 1,) int64 offsets ``(0, c0, c0 + c1, ...)`` of (R,) row lengths."""
    out = np.zeros(len(counts) + 1, np.int64)
    np.cumsum(counts, out=out[1:])
    return out


@dataclass(frozen=True, eq=False)
class RaggedArray:
    """R rows of varying length, stored flat.

    Attributes:
        offsets: (R + 1,) int64, rising (not strictly) from 0 to V; row ``r`` is
            ``values[offsets[r]:offsets[r + 1]]``.
        values: (V, ...) the values of all rows, row after row; any dtype.

    Built with inconsistent offsets it raises :class:`~golfer.errors.ShapeError`: the offsets
    are always computed by golfer (from row lengths), so a bad one is a bug, not bad input.
    """

    offsets: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        off, values = self.offsets, self.values
        if not isinstance(off, np.ndarray) or not isinstance(values, np.ndarray):
            raise ShapeError("ragged array: offsets and values must be numpy arrays")
        if off.ndim != 1 or off.shape[0] < 1 or off.dtype != np.int64:
            raise ShapeError(
                f"ragged array: offsets must be (R + 1,) int64, got {off.shape} {off.dtype}"
            )
        if values.ndim < 1:
            raise ShapeError("ragged array: values must have a first (value) axis")
        total = values.shape[0]
        if off[0] != 0 or off[-1] != total or np.any(np.diff(off) < 0):
            raise ShapeError(
                f"ragged array: offsets must rise from 0 to {total} (the number of values), "
                f"got {off[0]} .. {off[-1]}"
            )

    @classmethod
    def from_counts(cls, counts: np.ndarray | Sequence[int], values: np.ndarray) -> RaggedArray:
        """The rows of (R,) lengths ``counts`` over ``values`` (V, ...), V = sum of counts."""
        return cls(offsets_from_counts(counts), values)

    @classmethod
    def from_rows(
        cls, rows: Sequence[Sequence[object]], dtype: type, row_shape: tuple[int, ...] = ()
    ) -> RaggedArray:
        """The ragged array of Python ``rows``, each a sequence of values of shape ``row_shape``.

        ``from_rows([[1, 2], [], [3]], np.int64)`` has offsets (0, 2, 2, 3), values (1, 2, 3).
        """
        counts = [len(r) for r in rows]
        flat = [v for r in rows for v in r]
        values: np.ndarray = np.array(flat, dtype=dtype).reshape((len(flat), *row_shape))
        return cls(offsets_from_counts(counts), values)

    @classmethod
    def empty(
        cls, num_rows: int = 0, row_shape: tuple[int, ...] = (), dtype: type = np.int64
    ) -> RaggedArray:
        """``num_rows`` rows without values; values ``(0, *row_shape)`` of ``dtype``."""
        return cls(np.zeros(num_rows + 1, np.int64), np.zeros((0, *row_shape), dtype))

    @property
    def num_rows(self) -> int:
        """R."""
        return int(self.offsets.shape[0] - 1)

    def __len__(self) -> int:
        return self.num_rows

    def __getitem__(self, row: int) -> np.ndarray:
        """(L, ...) the values of ``row`` (a view, not a copy)."""
        num_rows = len(self.offsets) - 1
        if row < 0:
            row += num_rows
        if not 0 <= row < num_rows:
            raise IndexError(f"row {row} of a ragged array of {num_rows} rows")
        return self.values[self.offsets[row] : self.offsets[row + 1]]

    def __iter__(self) -> Iterator[np.ndarray]:
        off = self.offsets.tolist()
        for start, end in pairwise(off):
            yield self.values[start:end]

    def lengths(self) -> np.ndarray:
        """(R,) int64 row lengths."""
        return np.diff(self.offsets)

    def row_index(self) -> np.ndarray:
        """(V,) int64 index of the row each value belongs to."""
        return np.repeat(np.arange(self.num_rows), self.lengths())

    def with_values(self, values: np.ndarray) -> RaggedArray:
        """The same rows over new ``values`` (V, ...): the same count, any row shape or dtype."""
        return RaggedArray(self.offsets, values)

    def keep(self, rows: np.ndarray, values: np.ndarray | None = None) -> RaggedArray:
        """The rows where ``rows`` (R,) bool is true, with the values where ``values`` (V,) bool
        is true (all of them if ``None``); row order and value order are kept.
        """
        if rows.shape != (self.num_rows,) or (
            values is not None and values.shape != (len(self.values),)
        ):
            raise ShapeError(
                f"ragged array keep: masks {rows.shape} and "
                f"{None if values is None else values.shape} for {self.num_rows} rows, "
                f"{len(self.values)} values"
            )
        owner = self.row_index()
        selected = rows[owner] if values is None else rows[owner] & values
        counts = np.bincount(owner[selected], minlength=self.num_rows)[rows]
        return RaggedArray(offsets_from_counts(counts), self.values[selected])


def concatenate(parts: Sequence[RaggedArray]) -> RaggedArray:
    """The rows of ``parts``, one after the other (values of equal row shape and dtype).

    At least one part is needed: it gives the row shape and dtype.
    """
    if not parts:
        raise ShapeError("ragged concatenate: no parts")
    counts = np.concatenate([p.lengths() for p in parts])
    return RaggedArray(offsets_from_counts(counts), np.concatenate([p.values for p in parts]))


__all__ = ["RaggedArray", "concatenate", "offsets_from_counts"]
