"""Exceptions of golfer.

Every error a user can cause (bad files, bad configs, bad arguments) is a :class:`GolferError`;
the command line prints its message and exits non-zero without a traceback.
"""

from __future__ import annotations

from pathlib import Path


class GolferError(Exception):
    """Base class of errors caused by input, configuration or environment."""


class ConfigError(GolferError, ValueError):
    """A configuration value or key is invalid; the message names the key."""


class DataError(GolferError, ValueError):
    """Input data is missing or invalid."""


class RecordError(DataError):
    """A record of a file cannot be read or decoded.

    Attributes:
        path: the file.
        index: 0-based index of the record in the file (``None`` where the file itself is bad).
    """

    def __init__(self, path: str | Path, index: int | None, reason: str) -> None:
        self.path = str(path)
        self.index = index
        self.reason = reason
        where = f"{self.path}" if index is None else f"{self.path}, record {index}"
        super().__init__(f"{where}: {reason}")

    def __reduce__(self) -> tuple[type[RecordError], tuple[str, int | None, str]]:
        # Rebuild from the constructor's arguments, so that the error crosses process boundaries
        # (multiprocessing pools, DataLoader workers) intact instead of killing the pool.
        return (type(self), (self.path, self.index, self.reason))


class ShapeError(ValueError):
    """An internal array has the wrong shape, dtype or count.

    A bug in golfer or in the code calling it, not a mistake in the user's input: deliberately
    not a :class:`GolferError`, so that the command line shows the traceback.
    """


class CheckpointError(GolferError):
    """A checkpoint is missing, corrupted or belongs to another configuration."""


class MissingDependencyError(GolferError, ImportError):
    """An optional dependency is not installed; the message says how to install it."""
