"""Predictions of many targets in the world frame, and their file format.

A predictions file is an uncompressed ``.npz`` (numpy zip, no pickle) holding the arrays below
plus ``format_version``. It is written atomically: a crash never leaves half a file.

===================  ================  =====================================================
key                  shape / dtype     meaning
===================  ================  =====================================================
``scenario_ids``     (N,) unicode      scenario of each target
``track_ids``        (N,) int64        track id of each target
``object_types``     (N,) int8         :class:`~golfer.constants.ObjectType`
``trajectories_xy``  (N, K, 80, 2) f4  world-frame positions at track steps 11..90 (10 Hz)
``scores``           (N, K) float32    mode probabilities (each row sums to 1)
===================  ================  =====================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from golfer.atomic import atomic_open
from golfer.constants import MAX_TRAJECTORIES, NUM_FUTURE_STEPS
from golfer.errors import DataError

FORMAT_VERSION = 1


@dataclass(frozen=True, eq=False)
class Predictions:
    """K world-frame trajectories with scores for each of N targets.

    Attributes:
        scenario_ids: (N,) unicode.
        track_ids: (N,) int64.
        object_types: (N,) int8.
        trajectories_xy: (N, K, 80, 2) float32, world frame, track steps 11..90.
        scores: (N, K) float32, non-negative.
    """

    scenario_ids: np.ndarray
    track_ids: np.ndarray
    object_types: np.ndarray
    trajectories_xy: np.ndarray
    scores: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.scenario_ids)
        if self.scenario_ids.ndim != 1 or self.scenario_ids.dtype.kind != "U":
            raise DataError("predictions.scenario_ids: expected a 1-D unicode array")
        for name, dtype in (("track_ids", np.int64), ("object_types", np.int8)):
            arr = getattr(self, name)
            if arr.shape != (n,) or arr.dtype != dtype:
                raise DataError(f"predictions.{name}: expected ({n},) {np.dtype(dtype)}")
        t = self.trajectories_xy
        if t.ndim != 4 or t.shape[0] != n or t.shape[2:] != (NUM_FUTURE_STEPS, 2):
            raise DataError(
                f"predictions.trajectories_xy: expected ({n}, K, {NUM_FUTURE_STEPS}, 2), got {t.shape}"
            )
        if t.dtype != np.float32 or self.scores.dtype != np.float32:
            raise DataError("predictions: trajectories_xy and scores must be float32")
        if self.scores.shape != t.shape[:2]:
            raise DataError(f"predictions.scores: expected {t.shape[:2]}, got {self.scores.shape}")
        if n and t.shape[1] == 0:
            raise DataError("predictions: zero trajectories per target (K = 0)")
        for name, values in (("trajectories_xy", t), ("scores", self.scores)):
            finite = np.isfinite(values).all(axis=tuple(range(1, values.ndim)))
            if not finite.all():
                i = int(np.flatnonzero(~finite)[0])
                raise DataError(
                    f"predictions.{name}: non-finite values for scenario "
                    f"{self.scenario_ids[i]} track {int(self.track_ids[i])} "
                    f"({int((~finite).sum())} targets affected)"
                )
        negative = (self.scores < 0).any(axis=1)
        if negative.any():
            i = int(np.flatnonzero(negative)[0])
            raise DataError(
                f"predictions.scores: negative score for scenario {self.scenario_ids[i]} "
                f"track {int(self.track_ids[i])}"
            )
        if n:
            order = np.lexsort((self.track_ids, self.scenario_ids))
            sid, tid = self.scenario_ids[order], self.track_ids[order]
            same = (sid[1:] == sid[:-1]) & (tid[1:] == tid[:-1])
            if same.any():
                j = int(np.flatnonzero(same)[0])
                raise DataError(
                    f"predictions: scenario {sid[j]} track {int(tid[j])} occurs "
                    f"{int(((sid == sid[j]) & (tid == tid[j])).sum())} times"
                )

    @property
    def num_targets(self) -> int:
        return int(self.track_ids.shape[0])

    @property
    def num_modes(self) -> int:
        return int(self.trajectories_xy.shape[1])

    @classmethod
    def concatenate(cls, parts: list[Predictions]) -> Predictions:
        """Predictions of all ``parts`` (same K) in order."""
        if not parts:
            raise DataError("predictions: no predictions to combine (no target was predicted)")
        return cls(
            scenario_ids=np.concatenate([p.scenario_ids for p in parts]),
            track_ids=np.concatenate([p.track_ids for p in parts]),
            object_types=np.concatenate([p.object_types for p in parts]),
            trajectories_xy=np.concatenate([p.trajectories_xy for p in parts]),
            scores=np.concatenate([p.scores for p in parts]),
        )

    def select(self, index: np.ndarray) -> Predictions:
        """The targets at ``index`` (an integer or boolean array)."""
        return Predictions(
            scenario_ids=self.scenario_ids[index],
            track_ids=self.track_ids[index],
            object_types=self.object_types[index],
            trajectories_xy=self.trajectories_xy[index],
            scores=self.scores[index],
        )

    def sorted_by_score(self, max_modes: int | None = None) -> Predictions:
        """The same targets with modes sorted by score, highest first (stable), keeping at most
        ``max_modes`` (the metrics and the submission use the first 6 by index)."""
        k = self.num_modes if max_modes is None else min(max_modes, self.num_modes)
        order = np.argsort(-self.scores, axis=1, kind="stable")[:, :k]
        rows = np.arange(self.num_targets)[:, None]
        return Predictions(
            scenario_ids=self.scenario_ids,
            track_ids=self.track_ids,
            object_types=self.object_types,
            trajectories_xy=np.ascontiguousarray(self.trajectories_xy[rows, order]),
            scores=np.ascontiguousarray(self.scores[rows, order]),
        )

    def challenge_modes(self) -> Predictions:
        """The modes the challenge scores: the :data:`~golfer.constants.MAX_TRAJECTORIES` (6)
        highest by score, sorted (evaluation, validation and the demo all cut here)."""
        return self.sorted_by_score(MAX_TRAJECTORIES)

    def save(self, path: str | Path) -> None:
        """Write atomically (temporary file in the same directory, then rename)."""
        with atomic_open(path, "wb") as fh:
            np.savez(
                fh,
                format_version=np.int64(FORMAT_VERSION),
                scenario_ids=self.scenario_ids,
                track_ids=self.track_ids,
                object_types=self.object_types,
                trajectories_xy=self.trajectories_xy,
                scores=self.scores,
            )

    @classmethod
    def load(cls, path: str | Path) -> Predictions:
        """Read a file written by :meth:`save`; errors name the file."""
        p = Path(path)
        if not p.is_file():
            raise DataError(f"{p}: predictions file not found")
        try:
            with np.load(p, allow_pickle=False) as z:
                version = int(z["format_version"])
                if version != FORMAT_VERSION:
                    raise DataError(f"{p}: predictions format {version}, expected {FORMAT_VERSION}")
                arrays = {k: z[k] for k in ("scenario_ids", "track_ids", "object_types")}
                arrays["trajectories_xy"] = z["trajectories_xy"]
                arrays["scores"] = z["scores"]
        except DataError:
            raise
        except Exception as exc:  # zipfile/KeyError/ValueError on a damaged file
            raise DataError(f"{p}: not a golfer predictions file ({exc})") from None
        try:
            return cls(**arrays)
        except DataError as exc:
            raise DataError(f"{p}: {exc}") from None
