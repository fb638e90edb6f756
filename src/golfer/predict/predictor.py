"""One-call inference: ``Predictor.from_run("runs/demo").predict(scenario)``.

A :class:`Predictor` holds one model (:meth:`Predictor.from_run`), several for the paper's
ensemble (:meth:`Predictor.from_runs`), or the constant-velocity baseline
(:meth:`Predictor.constant_velocity`). :meth:`Predictor.predict` takes one
:class:`~golfer.scenario.Scenario`, an iterable of them, or scenario TFRecord files (a path, a
glob or a list), builds each model's own features, runs the models with the goal fully masked,
converts the agent-frame outputs back to the world frame, ensembles, and returns
:class:`~golfer.predictions.Predictions`: for each target of ``tracks_to_predict``, K
world-frame trajectories (N, K, 80, 2) at track steps 11..90 with their scores (N, K), modes
sorted by score. ``golfer predict`` is this class on the command line.

    from golfer import Predictor
    from golfer.io import read_scenarios

    predictor = Predictor.from_run("runs/demo")
    scenario = next(iter(read_scenarios("data/val/*")))
    p = predictor.predict(scenario)             # Predictions of its targets
    p.trajectories_xy[0, 0]                     # best mode of the first target, (80, 2) metres
    ensemble = Predictor.from_runs(["runs/a", "runs/b"])
    ensemble.predict("data/val/*").save("ens.npz")
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from golfer.config import resolve_device
from golfer.constants import MAX_TRAJECTORIES
from golfer.errors import ConfigError
from golfer.predictions import Predictions
from golfer.scenario import Scenario

ScenarioSource = Scenario | Iterable[Scenario] | str | Path | Sequence[str | Path]
"""What :meth:`Predictor.predict` takes: scenarios, or files of them."""


def _as_data(source: ScenarioSource, reread: bool) -> Any:
    """Paths stay paths (each model streams them); scenarios become a list when read again."""
    if isinstance(source, Scenario):
        return [source]
    if isinstance(source, (str, Path)):
        return source
    if isinstance(source, Sequence) and source and all(isinstance(s, (str, Path)) for s in source):
        return source
    scenarios = source if isinstance(source, list) or not reread else list(source)
    return scenarios


@dataclass(frozen=True, eq=False)
class Predictor:
    """Models (or the baseline) ready to predict scenarios; build with a ``from_*`` method.

    Attributes:
        checkpoints: the loaded checkpoints (:class:`golfer.experiment.LoadedCheckpoint`); empty
            for the constant-velocity baseline.
        device: where the models run.
        num_modes: output modes of the ensemble (several checkpoints only).
        batch_size: targets per forward pass.
        fill_missing: predict targets the features skip with constant velocity instead of
            failing (counted in :attr:`golfer.predict.runner.PredictResult.num_filled`).
        speed_factors: the baseline's modes (baseline only).
    """

    checkpoints: tuple[Any, ...]
    device: str = "cpu"
    num_modes: int = MAX_TRAJECTORIES
    batch_size: int = 64
    fill_missing: bool = True
    speed_factors: tuple[float, ...] = (1.0,)

    def __post_init__(self) -> None:
        if self.batch_size < 1:
            raise ConfigError("batch_size must be >= 1")
        if self.num_modes < 1:
            raise ConfigError("num_modes must be >= 1")

    # --- construction ----------------------------------------------------------------------
    @classmethod
    def from_run(
        cls,
        path: str | Path,
        *,
        device: str = "auto",
        batch_size: int = 64,
        fill_missing: bool = True,
    ) -> Predictor:
        """The model of a run directory (its ``best.pt``, else ``last.pt``) or checkpoint file.

        Raises:
            CheckpointError: no checkpoint there, or an unreadable one (the message names it).
        """
        return cls.from_runs(
            [path], device=device, batch_size=batch_size, fill_missing=fill_missing
        )

    @classmethod
    def from_runs(
        cls,
        paths: Sequence[str | Path],
        *,
        num_modes: int = MAX_TRAJECTORIES,
        device: str = "auto",
        batch_size: int = 64,
        fill_missing: bool = True,
    ) -> Predictor:
        """The ensemble of several runs or checkpoints: the modes of all models of a target
        are clustered by weighted k-means into ``num_modes`` (:mod:`golfer.predict.ensemble`)."""
        from golfer.experiment import load_checkpoint

        if isinstance(paths, (str, Path)) or not paths:
            raise ConfigError("from_runs: expected a non-empty list of runs or checkpoints")
        dev = resolve_device(device)
        loaded = tuple(load_checkpoint(p, device=dev) for p in paths)
        return cls(loaded, dev, num_modes, batch_size, fill_missing)

    @classmethod
    def constant_velocity(cls, speed_factors: Sequence[float] = (1.0,)) -> Predictor:
        """The constant-velocity baseline, one mode per speed factor (no model)."""
        from golfer.predict.baseline import ConstantVelocityConfig

        config = ConstantVelocityConfig(tuple(speed_factors))
        return cls((), "cpu", len(config.speed_factors), speed_factors=config.speed_factors)

    # --- prediction ------------------------------------------------------------------------
    def predict(self, data: ScenarioSource, *, progress: bool = False) -> Predictions:
        """World-frame predictions of every target of ``data`` (see the module docstring)."""
        return self.run(data, progress=progress).predictions

    def run(
        self, data: ScenarioSource, *, progress: bool = False, skip_corrupt: bool = False
    ) -> Any:
        """Like :meth:`predict`, with what happened on the way: a
        :class:`golfer.predict.runner.PredictResult` (targets skipped by the features, filled ones).

        A corrupt record or an invalid scenario in ``data`` files stops it, naming file and
        record; with ``skip_corrupt`` that record alone is skipped and listed in
        ``corrupt_records``. A model with non-finite outputs is a ``CheckpointError``."""
        from golfer.predict.runner import predict_baseline, predict_checkpoints

        if not self.checkpoints:
            from golfer.predict.baseline import ConstantVelocityConfig

            config = ConstantVelocityConfig(self.speed_factors)
            return predict_baseline(_as_data(data, reread=False), config, skip_corrupt=skip_corrupt)
        return predict_checkpoints(
            self.checkpoints,
            _as_data(data, reread=len(self.checkpoints) > 1),
            batch_size=self.batch_size,
            device=self.device,
            num_clusters=self.num_modes,
            fill_missing=self.fill_missing,
            progress=progress,
            skip_corrupt=skip_corrupt,
        )

    def describe(self) -> str:
        """What predicts, naming each checkpoint file and its step."""
        if not self.checkpoints:
            factors = ", ".join(f"{f:g}" for f in self.speed_factors)
            return f"constant velocity, speed factor(s) {factors}"
        used = ", ".join(f"{c.path} (step {c.step})" for c in self.checkpoints)
        if len(self.checkpoints) == 1:
            return f"checkpoint {used}"
        return f"k-means ensemble of {len(self.checkpoints)} checkpoints into {self.num_modes} modes: {used}"
