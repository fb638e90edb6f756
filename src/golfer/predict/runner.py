"""Predictions of scenario files from one or several checkpoints (the ensemble), or the baseline.

Features are built on the fly from the scenarios with each checkpoint's own
:class:`~golfer.data.FeatureConfig`, so a checkpoint always sees the input it was trained on.
With several checkpoints, the predictions of all of them are combined by the paper's weighted
k-means ensemble (:mod:`golfer.predict.ensemble`).

Targets the feature pipeline skips (e.g. a target invalid at the current step) would leave holes
that ``evaluate`` and ``submit`` refuse; with ``fill_missing`` (the default) they are predicted by
the constant-velocity baseline instead, padded to the model's K modes (the rollout first with
score 1, copies with score 0), and counted in :attr:`PredictResult.num_filled`.

Nothing else is ever filled: a read error stops the prediction (with ``skip_corrupt``, the bad
record alone is skipped and counted in :attr:`PredictResult.corrupt_records`), and a model whose
outputs are not finite is a :class:`~golfer.errors.CheckpointError` naming the checkpoint.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from golfer.constants import MAX_TRAJECTORIES
from golfer.errors import CheckpointError, DataError
from golfer.predict.baseline import (
    ConstantVelocityConfig,
    constant_velocity,
    constant_velocity_scenario,
)
from golfer.predict.ensemble import ensemble_predictions
from golfer.predictions import Predictions
from golfer.scenario import Scenario

if TYPE_CHECKING:  # the checkpoint type imports torch; predicting the baseline does not need it
    from golfer.experiment.checkpoint import LoadedCheckpoint

log = logging.getLogger(__name__)

DataSpec = str | Path | Sequence[str | Path] | Iterable[Scenario]
"""Scenario files (a path, glob or list of them), or scenarios (read once per checkpoint)."""


@dataclass(frozen=True, eq=False)
class PredictResult:
    """Predictions and what happened on the way.

    Attributes:
        predictions: world-frame predictions of every required target.
        num_models: checkpoints used (0 for the baseline).
        skipped: targets the feature pipeline skipped, by reason (summed over checkpoints).
        num_filled: targets predicted by the constant-velocity fallback (with several
            checkpoints, the most of any one of them).
        corrupt_records: one line per record skipped (``skip_corrupt``), naming file and record.
    """

    predictions: Predictions
    num_models: int
    skipped: Counter[str] = field(default_factory=Counter)
    num_filled: int = 0
    corrupt_records: list[str] = field(default_factory=list)


def _scenarios(
    data: DataSpec, skip_corrupt: bool = False, messages: list[str] | None = None
) -> Iterator[Scenario]:
    if isinstance(data, (str, Path)) or (
        isinstance(data, Sequence) and all(isinstance(d, (str, Path)) for d in data)
    ):
        from golfer.io import ReadStats, read_scenarios

        stats = ReadStats()
        yield from read_scenarios(data, skip_corrupt=skip_corrupt, stats=stats)  # type: ignore[arg-type]
        if messages is not None:
            messages.extend(stats.messages)
        return
    yield from data  # type: ignore[misc]


def _pad_modes(p: Predictions, k: int) -> Predictions:
    """``p`` (K = 1) with its mode repeated to ``k`` modes; copies score 0."""
    if p.num_modes == k:
        return p
    scores = np.zeros((p.num_targets, k), np.float32)
    scores[:, 0] = 1.0
    return Predictions(
        scenario_ids=p.scenario_ids,
        track_ids=p.track_ids,
        object_types=p.object_types,
        trajectories_xy=np.repeat(p.trajectories_xy[:, :1], k, axis=1),
        scores=scores,
    )


def fill_missing_targets(
    predictions: Predictions, baseline: Predictions
) -> tuple[Predictions, int]:
    """``predictions`` plus the ``baseline`` predictions of the targets they lack.

    Args:
        predictions: a model's predictions (K modes).
        baseline: constant-velocity predictions of every required target of the same data.

    Returns:
        (the completed predictions, the number of targets taken from ``baseline``).
    """
    have = set(zip(predictions.scenario_ids.tolist(), predictions.track_ids.tolist()))
    missing = np.array(
        [
            key not in have
            for key in zip(baseline.scenario_ids.tolist(), baseline.track_ids.tolist())
        ],
        dtype=bool,
    )
    if not missing.any():
        return predictions, 0
    filled = _pad_modes(baseline.select(missing), predictions.num_modes)
    return Predictions.concatenate([predictions, filled]), filled.num_targets


def _recording_baseline(
    scenarios: Iterator[Scenario], sink: list[Predictions]
) -> Iterator[Scenario]:
    # The baseline rides along the feature pass, so filling skipped targets needs no second read.
    for scenario in scenarios:
        sink.append(constant_velocity_scenario(scenario))
        yield scenario


def predict_checkpoints(
    checkpoints: Sequence[LoadedCheckpoint],
    data: DataSpec,
    *,
    batch_size: int = 64,
    device: str = "cpu",
    num_clusters: int = MAX_TRAJECTORIES,
    fill_missing: bool = True,
    progress: bool = False,
    skip_corrupt: bool = False,
) -> PredictResult:
    """Predict every target of ``data`` with each loaded checkpoint, then ensemble.

    Args:
        checkpoints: :class:`golfer.experiment.LoadedCheckpoint` objects (config + model).
        data: scenario files (a path, glob or list; see :func:`golfer.io.expand_paths`).
        batch_size: targets per forward pass.
        device: torch device for inference.
        num_clusters: output modes of the ensemble (several checkpoints only).
        fill_missing: predict targets the features skip with the constant-velocity baseline
            (only those: read errors and model failures are raised, never filled).
        skip_corrupt: skip corrupt records (and invalid scenarios), listing them in the result,
            instead of stopping at the first.
        progress: show progress per checkpoint on stderr (:mod:`golfer.progress`).
    """
    if not checkpoints:
        raise DataError("predict: no checkpoint given")
    run = _PredictRun(
        data=data,
        batch_size=batch_size,
        device=device,
        fill_missing=fill_missing,
        progress=progress,
        skip_corrupt=skip_corrupt,
        num_checkpoints=len(checkpoints),
    )
    parts = [_predict_one(run, i, ckpt) for i, ckpt in enumerate(checkpoints)]
    if run.skipped:
        log.warning(
            "feature pipeline skipped targets: %s",
            ", ".join(f"{reason} {count}" for reason, count in sorted(run.skipped.items())),
        )
    if len(parts) == 1:
        predictions = parts[0].sorted_by_score()
    else:
        predictions = ensemble_predictions(parts, num_clusters)
    return PredictResult(predictions, len(parts), run.skipped, run.filled_total, run.corrupt)


@dataclass(eq=False)
class _PredictRun:
    """The arguments of one :func:`predict_checkpoints` call and what its checkpoints share.

    Attributes:
        skipped: targets the feature pipeline skipped, by reason (all checkpoints).
        baseline: constant-velocity predictions of every target, recorded on the first pass
            (``fill_missing``).
        corrupt: the records skipped on the first pass.
        filled_total: the most targets any one checkpoint took from the baseline.
    """

    data: DataSpec
    batch_size: int
    device: str
    fill_missing: bool
    progress: bool
    skip_corrupt: bool
    num_checkpoints: int
    skipped: Counter[str] = field(default_factory=Counter)
    baseline: list[Predictions] = field(default_factory=list)
    corrupt: list[str] = field(default_factory=list)
    filled_total: int = 0


def _predict_one(run: _PredictRun, i: int, ckpt: LoadedCheckpoint) -> Predictions:
    """The predictions of the ``i``-th checkpoint, with the baseline's for the skipped targets."""
    from golfer.data import iter_scenario_batches
    from golfer.predict.inference import NoSamplesError, predict_batches
    from golfer.progress import progress as show_progress

    first = i == 0
    scenarios = _scenarios(run.data, run.skip_corrupt, run.corrupt if first else None)
    if run.fill_missing and first:
        scenarios = _recording_baseline(scenarios, run.baseline)
    batches = iter_scenario_batches(
        scenarios, ckpt.config.features, run.batch_size, skipped=run.skipped
    )
    n = run.num_checkpoints
    desc = f"predict {i + 1}/{n}" if n > 1 else "predict"
    bar = show_progress(batches, desc=desc, unit="batch", enabled=run.progress)
    try:
        part = predict_batches(ckpt.model, bar, run.device)
    except NoSamplesError:
        part = _baseline_only(run, ckpt)
    except CheckpointError as exc:
        raise CheckpointError(f"{ckpt.path}: {exc}") from None
    if run.fill_missing and run.baseline:
        part, filled = fill_missing_targets(part, Predictions.concatenate(run.baseline))
        run.filled_total = max(run.filled_total, filled)
    return part


def _baseline_only(run: _PredictRun, ckpt: LoadedCheckpoint) -> Predictions:
    """No target could be featurised: the baseline's predictions, or why there are none."""
    from golfer.data.sample import SKIP_NO_TARGETS

    targets_skipped = sum(n for r, n in run.skipped.items() if r != SKIP_NO_TARGETS)
    if not targets_skipped:
        raise DataError(
            "predict: the scenarios hold no tracks_to_predict (nothing to predict)"
        ) from None
    if not run.fill_missing:
        raise DataError(
            f"predict: none of the {targets_skipped} targets could be featurised "
            f"({', '.join(f'{r} {n}' for r, n in sorted(run.skipped.items()))})"
        ) from None
    log.warning("checkpoint %s: no target could be featurised", ckpt.path)
    part = _pad_modes(Predictions.concatenate(run.baseline), int(ckpt.config.model.num_modes))
    run.filled_total = max(run.filled_total, part.num_targets)
    return part


def predict_baseline(
    data: DataSpec, config: ConstantVelocityConfig | None = None, *, skip_corrupt: bool = False
) -> PredictResult:
    """Constant-velocity predictions of every target of ``data``."""
    corrupt: list[str] = []
    scenarios = _scenarios(data, skip_corrupt, corrupt)
    predictions = constant_velocity(scenarios, config or ConstantVelocityConfig())
    return PredictResult(predictions, 0, corrupt_records=corrupt)
