"""The end-to-end demo on embedded default data (``golfer demo``).

simulate (SUMO: training, validation and testing splits) -> preprocess -> train (the ``demo``
experiment, i.e. ``configs/demo.yaml``) -> predict the validation split -> evaluate against the
constant-velocity baseline in the same run -> pictures, the HTML report and the web viewer -> a
challenge submission for the simulated testing split. Every stage calls the same public function as its command.

``OUT`` receives::

    data/{training,validation,testing}/   simulated WOMD-format TFRecords
    cache/                                preprocessed training samples
    run/                                  training run (config.yaml, checkpoints/last.pt and
                                          best.pt, tb/, train.log, metrics.jsonl, ...)
    predictions/{golfer,constant_velocity,testing}.npz
    metrics.json                          {"golfer": {...}, "constant_velocity": {...}}
    report.md                             tables, timings, machine
    viz/*.png                             pictures of validation scenarios
    report/index.html                     HTML evaluation report (golfer vs the baseline)
    report/viewer.html                    web viewer of the validation scenarios
    report/targets_*.csv                  per-target results
    submission.tar.gz                     submission for the testing split
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from golfer.atomic import atomic_write_text
from golfer.config import check, resolve_device
from golfer.errors import ConfigError
from golfer.metrics.result import LEADERBOARD_KEYS

if TYPE_CHECKING:
    from golfer.challenge.submission import SubmissionSummary
    from golfer.experiment import ExperimentConfig, LoadedCheckpoint, TrainConfig
    from golfer.metrics.evaluate import EvaluationResult
    from golfer.predictions import Predictions
    from golfer.train import TrainSummary


@dataclass(frozen=True)
class DemoConfig:
    """Sizes of the demo.

    Attributes:
        train_scenarios, val_scenarios, test_scenarios: simulated scenarios per split.
        train_windows_per_network, train_window_stride_steps: the training split's windows
            (many per network, overlapping: cheap to simulate; the quality benchmark's choice);
            validation and testing use ``eval_windows_per_network`` and
            ``eval_window_stride_steps`` (None: the simulator's non-overlapping defaults, so that
            they span many networks).
        train_steps: optimizer steps (the ``demo`` experiment's schedule is stretched to them).
        viz_scenarios: validation scenarios drawn.
        validations: validations of the model during training, evenly spaced, the last at the
            end (validation curves and pictures in TensorBoard, ``best.pt``).
        seed: simulation and training seed.
    """

    train_scenarios: int = 600
    val_scenarios: int = 100
    test_scenarios: int = 50
    train_steps: int = 1500
    train_windows_per_network: int = 25
    train_window_stride_steps: int = 30
    eval_windows_per_network: int | None = None
    eval_window_stride_steps: int | None = None
    viz_scenarios: int = 4
    validations: int = 3
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("train_scenarios", "val_scenarios", "test_scenarios", "train_steps"):
            check(getattr(self, name) >= 1, f"demo.{name} must be >= 1")
        check(self.viz_scenarios >= 0, "demo.viz_scenarios must be >= 0")
        check(self.validations >= 1, "demo.validations must be >= 1")


FULL = DemoConfig()
QUICK = DemoConfig(
    train_scenarios=80,
    val_scenarios=16,
    test_scenarios=8,
    train_steps=8,
    eval_windows_per_network=16,
    eval_window_stride_steps=30,
    viz_scenarios=2,
    validations=1,
)


@dataclass
class DemoResult:
    """Where everything is and what came out."""

    out_dir: Path
    metrics: dict[str, dict[str, Any]]
    timings_s: dict[str, float] = field(default_factory=dict)
    paths: dict[str, Path] = field(default_factory=dict)


def _machine() -> str:
    import torch

    cpu = platform.processor() or platform.machine()
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else "no GPU"
    return (
        f"{platform.system()} {cpu}, {os.cpu_count()} CPU cores, {gpu}; "
        f"Python {platform.python_version()}, torch {torch.__version__}"
    )


def _comparison_table(metrics: dict[str, dict[str, Any]]) -> str:
    header = "| model | " + " | ".join(LEADERBOARD_KEYS) + " |"
    rule = "|" + "---|" * (len(LEADERBOARD_KEYS) + 1)
    rows = [
        f"| {name} | " + " | ".join(f"{m[k]:.4f}" for k in LEADERBOARD_KEYS) + " |"
        for name, m in metrics.items()
    ]
    return "\n".join([header, rule, *rows])


def _html_report(
    out: Path,
    results: dict[str, Any],
    predictions: dict[str, Any],
    val_glob: str,
    summary: Any,
    checkpoint: Any,
) -> dict[str, Path]:
    """The HTML report and the viewer of the validation split (``OUT/report``)."""
    from golfer.io import expand_paths, read_scenarios
    from golfer.model import count_parameters
    from golfer.pipeline.report import default_provenance, write_report

    provenance = default_provenance(
        expand_paths(val_glob), {n: out / "predictions" / f"{n}.npz" for n in predictions}
    )
    n_params = count_parameters(checkpoint.model, trainable_only=False)
    provenance["model"] = (
        f"the demo experiment (configs/demo.yaml), {n_params:,} parameters, {summary.step} "
        f"training steps, checkpoint {summary.last_checkpoint}"
    )
    provenance["data"] = "SUMO-simulated WOMD-format scenarios (golfer simulate), validation split"
    written = write_report(
        out / "report",
        results,
        predictions,
        lambda: read_scenarios(val_glob),
        provenance=provenance,
        title="golfer demo: validation split",
    )
    return {"html_report": written.index, "viewer": written.viewer}


def _breakdown_table(metrics: dict[str, dict[str, Any]]) -> str:
    """golfer against the baseline per object type and per horizon (minADE and soft mAP)."""
    g, c = metrics["golfer"], metrics["constant_velocity"]
    rows = [
        "| group | golfer minADE (m) | baseline minADE (m) | golfer soft mAP | baseline soft mAP "
        "| golfer better on both |",
        "|---|---|---|---|---|---|",
    ]
    for group in ("by_type", "by_time"):
        for key, gm in g[group].items():
            cm = c[group][key]
            better = gm["min_ade"] < cm["min_ade"] and gm["soft_map"] > cm["soft_map"]
            rows.append(
                f"| {key} | {gm['min_ade']:.3f} | {cm['min_ade']:.3f} | {gm['soft_map']:.4f} | "
                f"{cm['soft_map']:.4f} | {'yes' if better else 'no'} |"
            )
    return "\n".join(rows)


@dataclass
class _DemoRun:
    """One demo run: where it writes, how it runs, and the timings and paths so far."""

    out: Path
    config: DemoConfig
    workers: int
    device: str
    progress: bool
    log: Callable[[str], None]
    started: float = field(default_factory=time.perf_counter)
    load_start: float = field(default_factory=lambda: os.getloadavg()[0])
    timings: dict[str, float] = field(default_factory=dict)
    paths: dict[str, Path] = field(default_factory=dict)

    @property
    def val_glob(self) -> str:
        return str(self.out / "data" / "validation" / "*")

    @property
    def test_glob(self) -> str:
        return str(self.out / "data" / "testing" / "*")

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Log the stage's start and, if it succeeds, its time (kept in ``timings``)."""
        t0 = time.perf_counter()
        self.log(f"[demo] {name} ...")
        yield
        self.timings[name] = time.perf_counter() - t0
        self.log(f"[demo] {name}: {self.timings[name]:.1f} s")


def _simulate_splits(run: _DemoRun) -> None:
    from golfer.sim import simulate

    with run.stage("simulate"):
        counts = {
            "training": run.config.train_scenarios,
            "validation": run.config.val_scenarios,
            "testing": run.config.test_scenarios,
        }
        for i, (split, n) in enumerate(counts.items()):
            training = split == "training"
            simulate(
                run.out / "data" / split,
                n,
                split=split,
                seed=run.config.seed * 10 + i,
                workers=run.workers,
                progress=run.progress,
                windows_per_network=(
                    run.config.train_windows_per_network
                    if training
                    else run.config.eval_windows_per_network
                ),
                window_stride_steps=(
                    run.config.train_window_stride_steps
                    if training
                    else run.config.eval_window_stride_steps
                ),
            )


def _preprocess_training(run: _DemoRun, base: ExperimentConfig) -> Path:
    """Preprocess the training split with the demo experiment's features; the cache."""
    from golfer.data import preprocess

    cache = run.out / "cache"
    with run.stage("preprocess"):
        # Every agent with enough future is a training sample, not only the tracks_to_predict.
        preprocess(
            str(run.out / "data" / "training"),
            cache,
            base.features,
            split="training",
            all_agents=True,
            workers=run.workers,
            progress=run.progress,
        )
    return cache


@dataclass(frozen=True)
class _Trained:
    """What training gave: its summary, the last checkpoint (loaded) and the recipe it ran."""

    summary: TrainSummary
    checkpoint: LoadedCheckpoint
    recipe: TrainConfig


def _train_model(run: _DemoRun, base: ExperimentConfig, cache: Path) -> _Trained:
    """Train the demo experiment on ``cache``."""
    from golfer.experiment import load_checkpoint
    from golfer.train import train

    with run.stage("train"):
        steps = run.config.train_steps
        tc = replace(
            base.train,
            train_cache=str(cache),
            # Validation curves, prediction pictures and best.pt in TensorBoard; it does not change
            # the training itself (the data order and goal masking are seeded per step).
            val_data=run.val_glob,
            max_steps=steps,
            epochs=None,
            warmup_steps=min(base.train.warmup_steps, max(1, steps // 10), steps - 1),
            checkpoint_every=steps,
            validate_every=max(1, steps // run.config.validations),
            seed=run.config.seed,
            num_workers=min(base.train.num_workers, run.workers),
        )
        experiment = replace(base, train=tc)
        summary = train(experiment, run.out / "run", device=run.device, progress=run.progress)
        checkpoint = load_checkpoint(summary.last_checkpoint, device=run.device)
        run.paths["checkpoint"] = summary.last_checkpoint
        run.paths["tensorboard"] = run.out / "run" / "tb"
    return _Trained(summary, checkpoint, tc)


def _predict_validation(run: _DemoRun, checkpoint: LoadedCheckpoint) -> dict[str, Predictions]:
    """golfer's and the constant-velocity baseline's predictions of the validation split."""
    from golfer.predict import predict_baseline, predict_checkpoints

    with run.stage("predict"):
        pred_dir = run.out / "predictions"
        golfer_pred = predict_checkpoints(
            [checkpoint], run.val_glob, device=run.device, progress=run.progress
        ).predictions
        golfer_pred.save(pred_dir / "golfer.npz")
        cv_pred = predict_baseline(run.val_glob).predictions
        cv_pred.save(pred_dir / "constant_velocity.npz")
        run.paths["predictions"] = pred_dir / "golfer.npz"
    return {"golfer": golfer_pred, "constant_velocity": cv_pred}


def _evaluate(
    run: _DemoRun, predictions: dict[str, Predictions]
) -> tuple[dict[str, EvaluationResult], dict[str, dict[str, Any]]]:
    """Both models on the validation split: the results and their summaries (metrics.json)."""
    from golfer.io import read_scenarios
    from golfer.metrics import evaluate_predictions

    with run.stage("evaluate"):
        results = {
            "golfer": evaluate_predictions(
                predictions["golfer"].challenge_modes(),
                read_scenarios(run.val_glob),
                per_target=True,
            ),
            "constant_velocity": evaluate_predictions(
                predictions["constant_velocity"], read_scenarios(run.val_glob), per_target=True
            ),
        }
        metrics = {name: r.summary.to_dict() for name, r in results.items()}
        atomic_write_text(run.out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
        run.paths["metrics"] = run.out / "metrics.json"
    return results, metrics


def _pictures(
    run: _DemoRun,
    results: dict[str, EvaluationResult],
    predictions: dict[str, Predictions],
    trained: _Trained,
) -> None:
    """PNGs of validation scenarios, the HTML report and the viewer."""
    from golfer.io import read_scenarios

    with run.stage("viz"):
        from golfer.viz.pictures import render_scenarios

        viz_dir = run.out / "viz"
        if run.config.viz_scenarios:
            render_scenarios(
                read_scenarios(run.val_glob),
                viz_dir,
                predictions["golfer"],
                max_scenarios=run.config.viz_scenarios,
                progress=run.progress,
            )
        run.paths["viz"] = viz_dir
        run.paths.update(
            _html_report(
                run.out, results, predictions, run.val_glob, trained.summary, trained.checkpoint
            )
        )


def _submit(run: _DemoRun, checkpoint: LoadedCheckpoint) -> tuple[SubmissionSummary, int]:
    """A challenge submission for the testing split; it and the model's parameter count."""
    from golfer.challenge.submission import (
        RequiredTargets,
        SubmissionMetadata,
        format_parameter_count,
        write_submission,
    )
    from golfer.io import read_scenarios
    from golfer.model import count_parameters
    from golfer.predict import predict_checkpoints

    with run.stage("submit"):
        test_pred = predict_checkpoints(
            [checkpoint], run.test_glob, device=run.device, progress=run.progress
        ).predictions
        test_pred.save(run.out / "predictions" / "testing.npz")
        n_params = count_parameters(checkpoint.model, trainable_only=False)
        sub = write_submission(
            run.out / "submission.tar.gz",
            test_pred,
            SubmissionMetadata(
                account_name="demo@example.com",
                unique_method_name="golfer-demo",
                authors=("golfer demo",),
                affiliation="golfer",
                description="golfer demo on SUMO-simulated WOMD-format data (not WOMD)",
                num_model_parameters=format_parameter_count(n_params),
            ),
            required=RequiredTargets.from_scenarios(read_scenarios(run.test_glob)),
        )
        run.paths["submission"] = sub.path
    return sub, n_params


def _report_header(run: _DemoRun, trained: _Trained, n_params: int) -> list[str]:
    """The first lines of report.md: title, machine, data and model."""
    from golfer.io import expand_paths

    n_files = len(expand_paths(run.val_glob))
    summary = trained.summary
    return [
        "# golfer demo report",
        "",
        f"Machine: {_machine()}; load average (1 min) {run.load_start:.1f} at the start, "
        f"{os.getloadavg()[0]:.1f} at the end (other work on the machine slows every stage).",
        "",
        f"Data: SUMO-simulated WOMD-format scenarios, {run.config.train_scenarios} training, "
        f"{run.config.val_scenarios} validation ({n_files} file(s)), {run.config.test_scenarios} testing "
        f"(seed {run.config.seed}). Model: the `demo` experiment (configs/demo.yaml), "
        f"{n_params:,} parameters, {summary.step} steps on {run.device}, final training loss "
        f"{summary.final_loss:.3f}. The tables are of the last checkpoint; training "
        f"validated every {trained.recipe.validate_every} steps (curves and pictures: "
        "`tensorboard --logdir run/tb`; the best one is run/checkpoints/best.pt).",
        "",
    ]


def _markdown_report(
    run: _DemoRun,
    results: dict[str, EvaluationResult],
    metrics: dict[str, dict[str, Any]],
    header: list[str],
    sub: SubmissionSummary,
) -> str:
    """report.md: ``header``, the comparison and the tables of both models, the timings and
    the submission."""
    g, c = metrics["golfer"], metrics["constant_velocity"]
    ratio = g["min_ade"] / c["min_ade"] if c["min_ade"] > 0 else float("nan")
    return "\n".join(
        [
            *header,
            "## Validation split: golfer against the constant-velocity baseline",
            "",
            "Interactive: `report/index.html` (leaderboard, metrics by type and horizon, "
            "per-target errors, calibration, worst targets) and `report/viewer.html` (the web "
            "viewer of the validation scenarios); per-target rows in `report/targets_*.csv`.",
            "",
            _comparison_table(metrics),
            "",
            _breakdown_table(metrics),
            "",
            f"golfer minADE / baseline minADE = {ratio:.3f}; soft mAP {g['soft_map']:.4f} vs "
            f"{c['soft_map']:.4f}.",
            "",
            "## golfer, per object type and horizon",
            "",
            "```",
            results["golfer"].format_table(),
            "```",
            "",
            "## constant velocity, per object type and horizon",
            "",
            "```",
            results["constant_velocity"].format_table(),
            "```",
            "",
            "## Timings",
            "",
            "| stage | seconds |",
            "|---|---|",
            *(f"| {k} | {v:.1f} |" for k, v in run.timings.items()),
            "",
            f"Submission: {sub.path.name}, {sub.num_scenarios} scenarios, {sub.num_objects} objects, "
            f"{sub.num_shards} shard(s).",
            "",
        ]
    )


def run_demo(
    out_dir: str | Path,
    config: DemoConfig = FULL,
    *,
    workers: int = 2,
    device: str = "auto",
    progress: bool = True,
    log: Callable[[str], None] = print,
) -> DemoResult:
    """Run the whole pipeline into ``out_dir`` (see the module docstring)."""
    from golfer.experiment import experiment_preset

    if workers < 1:
        raise ConfigError("workers must be >= 1")
    out = Path(out_dir)
    if (out / "run").exists():
        raise ConfigError(f"{out}: holds an earlier demo run; give a new or empty --out")
    out.mkdir(parents=True, exist_ok=True)
    run = _DemoRun(out, config, workers, resolve_device(device), progress, log)

    _simulate_splits(run)
    base = experiment_preset("demo")
    cache = _preprocess_training(run, base)
    trained = _train_model(run, base, cache)
    predictions = _predict_validation(run, trained.checkpoint)
    results, metrics = _evaluate(run, predictions)
    _pictures(run, results, predictions, trained)
    sub, n_params = _submit(run, trained.checkpoint)
    run.timings["total"] = time.perf_counter() - run.started

    header = _report_header(run, trained, n_params)
    atomic_write_text(out / "report.md", _markdown_report(run, results, metrics, header, sub))
    run.paths["report"] = out / "report.md"
    return DemoResult(out, metrics, run.timings, run.paths)
