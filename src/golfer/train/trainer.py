"""The training loop: one process or many (``torchrun``), CPU or GPU, resumable to the step.

Read top to bottom: set up (process group, data, model, optimizer, resumption), then the loop
``fetch -> step -> backward -> clip -> update -> log / validate / checkpoint``, then the end of
the run. Only rank 0 writes files; every rank runs the same steps.

Exact resumption rests on three facts: the batch order is a function of (seed, epoch) and the
position in the epoch follows from the step (:class:`~golfer.train.sampler.EpochBatchSampler`);
the goal-masking generator of each step is seeded from (seed, step, rank); and the checkpoint holds
model, optimizer, scheduler, scaler and global RNG states.
"""

from __future__ import annotations

import json
import logging
import math
import random
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
import torch
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn
from torch.utils.data import DataLoader, Dataset

from golfer.atomic import atomic_write_text, remove_stale_temporaries
from golfer.config import changed_keys, dump_yaml, to_dict
from golfer.data import Batch
from golfer.data.augment import draw_mirror_flags, mirror_batch
from golfer.errors import CheckpointError, ConfigError, DataError, GolferError
from golfer.experiment.checkpoint import (
    BEST_NAME,
    LAST_NAME,
    capture_rng_state,
    checkpoint_dir,
    config_of,
    load_model_weights,
    read_checkpoint,
    restore_rng_state,
    save_checkpoint,
)
from golfer.experiment.config import ExperimentConfig, TrainConfig, check_warmup
from golfer.model import GolferModel
from golfer.model.step import step
from golfer.progress import Progress
from golfer.train.data import make_train_loader, open_train_dataset
from golfer.train.distributed import (
    DistContext,
    all_reduce_sum,
    barrier,
    init_distributed,
    shutdown,
)
from golfer.train.pictures import log_prediction_pictures
from golfer.train.sampler import EpochBatchSampler
from golfer.train.schedule import make_scheduler
from golfer.train.tensorboard import NullWriter, ScalarWriter, open_writer
from golfer.train.validate import ValidationResult, validate

log = logging.getLogger(__name__)


class TrainingDivergedError(GolferError):
    """The loss became NaN or infinite; the message names the step and the batch."""


@dataclass(frozen=True)
class TrainSummary:
    """How a ``train`` call ended.

    Attributes:
        run_dir: the run directory.
        step: optimizer steps done in total (over all invocations of the run).
        total_steps: steps the run is planned for.
        last_checkpoint: ``checkpoints/last.pt``.
        best_checkpoint: ``checkpoints/best.pt`` (``None`` without validation).
        stop_reason: ``"finished"``, ``"stop_after_step"`` or ``"signal"`` (Ctrl-C / SIGTERM).
        final_loss: training loss of the last step (of an earlier invocation when this one ran
            none; NaN when no step ever ran, ``null`` in ``summary.json``).
        validation: last validation summary (``soft_map``, ``map``, ``min_ade``, ..., ``loss``).
        samples_per_s: training samples per second in this invocation (all ranks).
        data_wait_fraction: share of this invocation's loop time spent waiting for batches.
    """

    run_dir: Path
    step: int
    total_steps: int
    last_checkpoint: Path
    best_checkpoint: Path | None
    final_loss: float
    stop_reason: str = "finished"
    validation: dict[str, float] = field(default_factory=dict)
    samples_per_s: float = 0.0
    data_wait_fraction: float = 0.0

    @property
    def interrupted(self) -> bool:
        """Stopped by a signal (Ctrl-C / SIGTERM); a planned ``stop_after_step`` is not one."""
        return self.stop_reason == "signal"

    def to_dict(self) -> dict[str, Any]:
        out = {**self.__dict__, "interrupted": self.interrupted}
        for key in ("run_dir", "last_checkpoint", "best_checkpoint"):
            out[key] = None if out[key] is None else str(out[key])
        return out


class _StopRequest:
    """SIGINT / SIGTERM set a flag checked after each step; a second Ctrl-C stops at once."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, Any] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        del frame
        if self.requested and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.requested = True
        log.warning(
            "%s: finishing this step, writing a checkpoint, then exiting",
            signal.Signals(signum).name,
        )

    def __enter__(self) -> _StopRequest:
        if _in_main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


_MIRROR_SEED = 7919
"""Offsets the seed of the mirror flags' generator from the goal masks' (independent draws)."""


def _goal_generator(seed: int, step_index: int, rank: int) -> torch.Generator:
    # One generator per (seed, step, rank): resumption needs no generator state.
    return torch.Generator().manual_seed((seed * 1_000_003 + step_index) * 4099 + rank)


def _autocast(config: TrainConfig, device: torch.device) -> AbstractContextManager[Any]:
    if device.type != "cuda" or config.amp == "off":
        return nullcontext()
    dtype = torch.bfloat16 if config.amp == "bf16" else torch.float16
    return torch.autocast(device_type="cuda", dtype=dtype)


def make_optimizer(model: torch.nn.Module, config: TrainConfig) -> torch.optim.AdamW:
    """AdamW with weight decay on weight matrices only (biases and norm scales are not decayed).

    The fused kernel where this torch has one for the device: one pass over all tensors instead
    of CPU's default per-tensor loop, which launches several small kernels per parameter (the
    ``demo`` model has about a hundred); builds before torch 2.4 have it on CUDA only and get
    the plain loop.
    """
    decay = [p for p in model.parameters() if p.requires_grad and p.ndim >= 2]
    no_decay = [p for p in model.parameters() if p.requires_grad and p.ndim < 2]
    groups = [
        {"params": decay, "weight_decay": config.weight_decay},
        {"params": no_decay, "weight_decay": 0.0},
    ]
    beta1, beta2 = config.betas
    try:
        return torch.optim.AdamW(groups, lr=config.lr, betas=(beta1, beta2), fused=True)
    except (RuntimeError, ValueError):
        return torch.optim.AdamW(groups, lr=config.lr, betas=(beta1, beta2))


def make_weight_average(model: torch.nn.Module, config: TrainConfig) -> AveragedModel | None:
    """The exponential moving average of ``model``'s weights (``None`` when ``ema_decay`` is 0)."""
    if config.ema_decay <= 0:
        return None
    return AveragedModel(model, multi_avg_fn=get_ema_multi_avg_fn(config.ema_decay))


def total_steps_of(config: TrainConfig, batches_per_epoch: int) -> int:
    if config.max_steps is not None:
        return config.max_steps
    assert config.epochs is not None
    total = max(1, math.ceil(config.epochs * batches_per_epoch))
    try:
        check_warmup(config.warmup_steps, total)
    except ConfigError as exc:
        raise ConfigError(f"train.{exc} ({config.epochs} epochs of {batches_per_epoch})") from None
    return total


def _check_resume_config(config: ExperimentConfig, state: dict[str, Any]) -> None:
    saved = config_of(state)
    diff = changed_keys(saved.features, config.features, "features.") + changed_keys(
        saved.model, config.model, "model."
    )
    if diff:
        raise CheckpointError(
            f"{state['path']}: the run was trained with another config (differs in: {', '.join(diff)}); "
            "features and model cannot change when resuming"
        )


TEXT_LOG_NAME = "train.log"


class _TextLog:
    """``RUN_DIR/train.log``: what the run did, in plain lines (rank 0).

    The trainer writes the start, every logged step, each validation and checkpoint, and the
    end; :func:`_warnings_into` adds the warnings and errors of every golfer logger.
    """

    def __init__(self, path: Path | None) -> None:
        self.path = path

    def write(self, message: str) -> None:
        if self.path is None:
            return
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(f"{stamp} {message}\n")


@contextmanager
def _warnings_into(path: Path | None) -> Iterator[None]:
    """Copy golfer's warnings, and the error that ends a run, into the text log at ``path``."""
    if path is None:
        yield
        return
    handler = logging.FileHandler(path, encoding="utf-8", delay=True)
    handler.setLevel(logging.WARNING)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    logger = logging.getLogger("golfer")
    logger.addHandler(handler)
    try:
        yield
    except TrainingDivergedError as exc:
        _TextLog(path).write(f"ERROR {exc}")
        raise
    finally:
        logger.removeHandler(handler)
        handler.close()


class _JsonlLog:
    """``RUN_DIR/metrics.jsonl``: one JSON object per logged step or validation (rank 0)."""

    def __init__(self, path: Path | None) -> None:
        self.path = path

    def start(self, step_index: int) -> None:
        """Keep only the records up to ``step_index`` (0: none), so that a resumed run does
        not repeat the steps logged after its checkpoint."""
        if self.path is None or not self.path.is_file():
            return
        kept = []
        for line in self.path.read_text(errors="replace").splitlines():
            try:
                record = json.loads(line)
            except ValueError:
                continue  # a line cut by a kill
            if isinstance(record, dict) and int(record.get("step", 0)) <= step_index:
                kept.append(json.dumps(record) + "\n")
        atomic_write_text(self.path, "".join(kept))

    def write(self, record: dict[str, Any]) -> None:
        if self.path is None:
            return
        with self.path.open("a") as fh:
            fh.write(json.dumps(json_safe(record), allow_nan=False) + "\n")


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None``: strict JSON has no NaN."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


RUN_FILES = frozenset(
    {"config.yaml", "metrics.jsonl", "summary.json", "tb", "checkpoints", TEXT_LOG_NAME}
)
"""What a run directory holds; a folder with anything else is not a golfer run."""


def _run_temporary(name: str) -> bool:
    # ".config.yaml.HOST.PID.RANDOM.tmp" and the like, left by a killed run's atomic write.
    return (
        name.startswith(".")
        and name.endswith(".tmp")
        and name[1:].split(".")[0] in {f.split(".")[0] for f in RUN_FILES}
    )


def check_run_dir(run_dir: Path) -> None:
    """:class:`ConfigError` unless ``run_dir`` is absent, empty, or a golfer run's folder.

    A run killed before its first checkpoint may be started again in its folder; a folder of
    the user's (other files, or a ``config.yaml`` that is no experiment config) is refused, so
    that nothing of it is overwritten or appended to.
    """
    if not run_dir.exists():
        return
    if not run_dir.is_dir():
        raise ConfigError(f"{run_dir} is not a directory; choose another --out")
    names = {p.name for p in run_dir.iterdir()}
    foreign = sorted(n for n in names - RUN_FILES if not _run_temporary(n))
    if foreign:
        shown = ", ".join(foreign[:3]) + (" ..." if len(foreign) > 3 else "")
        raise ConfigError(
            f"{run_dir} is not empty and not a golfer run (it holds {shown}); "
            "choose a new or empty --out"
        )
    if "config.yaml" in names:
        from golfer.config import load_yaml
        from golfer.experiment.config import experiment_from_dict

        try:
            experiment_from_dict(load_yaml(run_dir / "config.yaml"), [])
        except GolferError:
            raise ConfigError(
                f"{run_dir}/config.yaml is not a golfer experiment config; choose a new or "
                "empty --out"
            ) from None


def train(
    config: ExperimentConfig,
    run_dir: str | Path,
    *,
    resume: bool = False,
    device: str = "auto",
    stop_after_step: int | None = None,
    progress: bool = True,
    dataset: Dataset[Any] | None = None,
) -> TrainSummary:
    """Train (or, with ``resume``, continue) the run in ``run_dir``.

    Under ``torchrun`` every rank calls this; rank 0 writes ``config.yaml``, ``checkpoints/``,
    ``metrics.jsonl``, ``summary.json``, ``train.log`` and ``tb/``. ``stop_after_step`` ends this invocation
    after that global step with a checkpoint, like a preemption, without changing the schedule.

    Raises:
        DataError: no cache at ``train.train_cache``, an empty cache, or one built with another
            feature config; no validation data at ``train.val_data``.
        CheckpointError: ``resume`` without a readable checkpoint, or with another model/features.
        ConfigError: ``run_dir`` already holds a run and ``resume`` is false.
        TrainingDivergedError: the loss became NaN/infinite (the last good checkpoint is kept).

    ``dataset`` (samples, as the cache yields them) replaces ``train.train_cache``, for tests and
    benchmarks.
    """
    ctx = init_distributed(device)
    threads = torch.get_num_threads()
    text_log = Path(run_dir) / TEXT_LOG_NAME if ctx.is_main else None
    try:
        with _warnings_into(text_log):
            return _train(config, Path(run_dir), ctx, resume, stop_after_step, progress, dataset)
    finally:
        torch.set_num_threads(threads)
        shutdown(ctx)


@dataclass
class _Run:
    """Everything the loop reads and changes, in one place (rather than in closures).

    ``average`` is the weight average (``train.ema_decay``) or ``None``. Attributes past
    ``text`` change as the run goes: ``step_index`` counts optimizer steps over all invocations
    of the run; ``last_saved`` is the step of the newest ``last.pt`` (-1: none written by this
    run yet).
    """

    config: ExperimentConfig
    run_dir: Path
    ctx: DistContext
    model: GolferModel
    train_model: torch.nn.Module
    optimizer: torch.optim.Optimizer
    scheduler: torch.optim.lr_scheduler.LambdaLR
    scaler: torch.amp.GradScaler
    sampler: EpochBatchSampler
    loader: DataLoader[Any]
    num_samples: int
    total_steps: int
    average: AveragedModel | None = None
    writer: ScalarWriter = field(default_factory=NullWriter)
    jsonl: _JsonlLog = field(default_factory=lambda: _JsonlLog(None))
    text: _TextLog = field(default_factory=lambda: _TextLog(None))
    step_index: int = 0
    best_soft_map: float = -math.inf
    last_val: dict[str, float] = field(default_factory=dict)
    last_saved: int = -1
    start_step: int = 0
    final_loss: float = math.nan
    stop_reason: str = "finished"
    wait_s: float = 0.0
    t_start: float = 0.0

    @property
    def tc(self) -> TrainConfig:
        return self.config.train

    @property
    def batches_per_epoch(self) -> int:
        return self.sampler.batches_per_epoch

    @property
    def eval_model(self) -> GolferModel:
        """The weights that validation, checkpoints' ``model`` and predictions use."""
        if self.average is None:
            return self.model
        averaged = self.average.module
        assert isinstance(averaged, GolferModel)
        return averaged

    @property
    def last_path(self) -> Path:
        return checkpoint_dir(self.run_dir) / LAST_NAME

    @property
    def best_path(self) -> Path:
        return checkpoint_dir(self.run_dir) / BEST_NAME

    def elapsed_s(self) -> float:
        return max(time.perf_counter() - self.t_start, 1e-9)

    def samples_per_s(self) -> float:
        return (self.step_index - self.start_step) * self.tc.batch_size / self.elapsed_s()


@dataclass(frozen=True)
class _StepStats:
    """One optimizer step, as logged: losses are means over ranks."""

    epoch: int
    loss: float
    nll: float
    ce: float
    lr: float
    grad_norm: float
    stop_requested: bool


def _train(
    config: ExperimentConfig,
    run_dir: Path,
    ctx: DistContext,
    resume: bool,
    stop_after_step: int | None,
    progress: bool,
    dataset: Dataset[Any] | None,
) -> TrainSummary:
    state = _resume_state(config, run_dir, resume)  # before anything is written
    if config.train.cpu_threads:
        torch.set_num_threads(config.train.cpu_threads)
    run = _set_up(config, run_dir, ctx, dataset)
    if state is not None:
        _restore(run, state)
    _wrap_ddp(run)
    _open_outputs(run, resumed=state is not None)
    with _StopRequest() as stop:
        _loop(run, stop, stop_after_step, progress)
    return _finish(run)


def _resume_state(config: ExperimentConfig, run_dir: Path, resume: bool) -> dict[str, Any] | None:
    last_path = checkpoint_dir(run_dir) / LAST_NAME
    if resume:
        if not last_path.is_file():
            raise CheckpointError(f"{run_dir}: nothing to resume (no checkpoints/{LAST_NAME})")
        state = read_checkpoint(last_path)
        _check_resume_config(config, state)
        return state
    if last_path.is_file():
        raise ConfigError(
            f"{run_dir} already holds a run ({last_path}); pass --resume {run_dir} to continue it "
            "or choose another --out"
        )
    check_run_dir(run_dir)
    return None


def _check_val_data(config: TrainConfig) -> None:
    if not config.val_data:
        return
    from golfer.io import expand_paths

    try:
        expand_paths(config.val_data)  # fail now, not after the first hours of training
    except GolferError as exc:
        raise DataError(f"train.val_data: {exc}") from None


def _set_up(
    config: ExperimentConfig, run_dir: Path, ctx: DistContext, dataset: Dataset[Any] | None
) -> _Run:
    """Data, model, optimizer and schedule; the seeds are set right before the model is built."""
    tc, dev = config.train, ctx.device
    if dataset is None:
        dataset = open_train_dataset(config)
    _check_val_data(tc)
    num_samples = len(dataset)  # type: ignore[arg-type]
    sampler = EpochBatchSampler(
        num_samples, tc.batch_size, seed=tc.seed, rank=ctx.rank, world_size=ctx.world_size
    )
    loader = make_train_loader(dataset, sampler, tc, dev)
    total_steps = total_steps_of(tc, sampler.batches_per_epoch)

    torch.manual_seed(tc.seed)
    np.random.seed(tc.seed % 2**32)  # noqa: NPY002 (the global generator other code may use)
    random.seed(tc.seed)
    model = GolferModel(config.model).to(dev)
    optimizer = make_optimizer(model, tc)
    scheduler = make_scheduler(optimizer, tc, total_steps)
    scaler = torch.amp.GradScaler("cuda", enabled=_uses_scaler(tc, dev))
    average = make_weight_average(model, tc)
    return _Run(
        config=config,
        run_dir=run_dir,
        ctx=ctx,
        model=model,
        train_model=model,
        optimizer=optimizer,
        scheduler=scheduler,
        scaler=scaler,
        sampler=sampler,
        loader=loader,
        num_samples=num_samples,
        total_steps=total_steps,
        average=average,
    )


def _uses_scaler(config: TrainConfig, device: torch.device) -> bool:
    return device.type == "cuda" and config.amp == "fp16"


def _restore(run: _Run, state: dict[str, Any]) -> None:
    """Continue from a checkpoint: weights, optimizer, schedule, scaler, RNGs and metrics."""
    has_train_weights = "train_weights" in state
    load_model_weights(run.model, state, "train_weights" if has_train_weights else "model")
    if run.average is not None:
        # A run that starts averaging on resume starts from the optimizer's weights.
        load_model_weights(run.average.module, state)
        run.average.n_averaged.fill_(int(state["step"]))
    run.optimizer.load_state_dict(state["optimizer"])
    run.scheduler.load_state_dict(state["scheduler"])
    if "scaler" in state and _uses_scaler(run.tc, run.ctx.device):
        run.scaler.load_state_dict(state["scaler"])
    restore_rng_state(state["rng"])
    run.step_index = run.last_saved = int(state["step"])
    run.final_loss = float(state.get("final_loss", math.nan))
    metrics = state.get("metrics") or {}
    run.best_soft_map = float(metrics.get("best_soft_map", -math.inf))
    run.last_val = {k: float(v) for k, v in metrics.items() if k != "best_soft_map"}
    saved_data = state.get("data") or {}
    if saved_data.get("num_samples", run.num_samples) != run.num_samples:
        log.warning(
            "the training data changed since the checkpoint (%s samples, now %d): "
            "the run continues, but not in the order an uninterrupted run would have seen",
            saved_data["num_samples"],
            run.num_samples,
        )
    log.info("resuming %s at step %d of %d", run.run_dir, run.step_index, run.total_steps)


def _wrap_ddp(run: _Run) -> None:
    if run.ctx.distributed:
        dev = run.ctx.device
        run.train_model = torch.nn.parallel.DistributedDataParallel(
            run.model, device_ids=[dev.index] if dev.type == "cuda" else None
        )


def _open_outputs(run: _Run, resumed: bool) -> None:
    """``config.yaml``, TensorBoard, ``metrics.jsonl`` and ``train.log`` (rank 0)."""
    if not run.ctx.is_main:
        return
    run.run_dir.mkdir(parents=True, exist_ok=True)
    # Temporaries of a killed run's atomic writes (of a target this run may not write again).
    for target in (run.last_path, run.best_path, run.run_dir / "config.yaml"):
        remove_stale_temporaries(target)
    remove_stale_temporaries(run.run_dir / "summary.json")
    atomic_write_text(run.run_dir / "config.yaml", dump_yaml(run.config))
    run.writer = open_writer(run.run_dir / "tb")
    run.jsonl = _JsonlLog(run.run_dir / "metrics.jsonl")
    run.jsonl.start(run.step_index)
    run.text = _TextLog(run.run_dir / TEXT_LOG_NAME)
    started = (
        f"training on {run.ctx.device} x{run.ctx.world_size}: {run.num_samples} samples, "
        f"{run.batches_per_epoch} steps/epoch, {run.total_steps} steps, "
        f"global batch {run.tc.batch_size}"
    )
    log.info("%s", started)
    run.text.write(
        (f"resumed at step {run.step_index}; " if resumed else "")
        + f"{started}; validation: {run.tc.val_data or 'none'}"
    )


def _checkpoint_state(run: _Run) -> dict[str, Any]:
    step_index, per_epoch = run.step_index, run.batches_per_epoch
    return {
        "config": to_dict(run.config),
        "step": step_index,
        "model": run.eval_model.state_dict(),
        **({} if run.average is None else {"train_weights": run.model.state_dict()}),
        "optimizer": run.optimizer.state_dict(),
        "scheduler": run.scheduler.state_dict(),
        "scaler": run.scaler.state_dict(),
        "rng": capture_rng_state(),
        "metrics": {**run.last_val, "best_soft_map": run.best_soft_map},
        "final_loss": run.final_loss,
        "world_size": run.ctx.world_size,
        # Implied by step and seed; stored to check that the data did not change on resume.
        "data": {
            "seed": run.tc.seed,
            "epoch": step_index // per_epoch,
            "batch_in_epoch": step_index % per_epoch,
            "batches_per_epoch": per_epoch,
            "num_samples": run.num_samples,
        },
    }


def _write_checkpoint(run: _Run, path: Path) -> None:
    if run.ctx.is_main:
        save_checkpoint(path, _checkpoint_state(run))
        run.text.write(f"step {run.step_index}: wrote {path}")
    barrier(run.ctx)


def _run_validation(run: _Run) -> None:
    """Validate, log, and write ``best.pt`` when soft mAP improved (every rank calls this)."""
    result: ValidationResult | None = validate(
        run.eval_model, run.config, run.ctx, autocast=_autocast(run.tc, run.ctx.device)
    )
    if result is None:
        run.model.train()
        return
    run.last_val = result.to_dict()
    if run.ctx.is_main:
        for key, value in run.last_val.items():
            run.writer.add_scalar(f"val/{key}", value, run.step_index)
        if not isinstance(run.writer, NullWriter):
            log_prediction_pictures(
                run.writer, run.eval_model, run.config, run.step_index, run.ctx.device
            )
        run.jsonl.write({"split": "val", "step": run.step_index, **run.last_val})
        log.info("step %d validation: %s", run.step_index, result.format_line())
        run.text.write(f"step {run.step_index} validation: {result.format_line()}")
    run.model.train()
    if result.summary.get("soft_map", -math.inf) > run.best_soft_map:
        run.best_soft_map = result.summary["soft_map"]
        _write_checkpoint(run, run.best_path)


def _loop(run: _Run, stop: _StopRequest, stop_after_step: int | None, progress: bool) -> None:
    """Epochs of ``fetch -> step -> log / validate / checkpoint`` until the run or a stop ends."""
    bar: Progress[None] = Progress(
        total=run.total_steps,
        initial=run.step_index,
        desc="train",
        unit="step",
        enabled=run.ctx.is_main and progress,
    )
    run.start_step = run.step_index
    run.t_start = time.perf_counter()
    run.model.train()
    while run.step_index < run.total_steps and run.stop_reason == "finished":
        if stop_after_step is not None and run.step_index >= stop_after_step:
            run.stop_reason = "stop_after_step"
            break
        epoch, start_batch = divmod(run.step_index, run.batches_per_epoch)
        run.sampler.set_epoch(epoch, start_batch)
        for batch in _timed(run, iter(run.loader)):
            stats = _optimizer_step(run, batch, epoch, stop)
            bar.update(1)
            bar.set_postfix(loss=f"{stats.loss:.3f}", samples_s=f"{run.samples_per_s():.0f}")
            _log_step(run, stats, log_lines=not (bar.enabled and bar.terminal))
            _after_step(run, stats, stop_after_step)
            if run.stop_reason != "finished" or run.step_index >= run.total_steps:
                break
    bar.close()


def _timed(run: _Run, batches: Iterator[Batch]) -> Iterator[Batch]:
    """``batches`` with the time spent waiting for each added to ``run.wait_s``."""
    while True:
        t_fetch = time.perf_counter()
        batch = next(batches, None)
        if batch is None:
            return
        run.wait_s += time.perf_counter() - t_fetch
        yield batch


def _augment(run: _Run, batch: Batch) -> Batch:
    """The training batch with its mirrored samples (``train.mirror_prob``) in place."""
    tc = run.tc
    if tc.mirror_prob == 0:
        return batch
    generator = _goal_generator(tc.seed + _MIRROR_SEED, run.step_index, run.ctx.rank)
    return mirror_batch(batch, draw_mirror_flags(batch.batch_size, tc.mirror_prob, generator))


def _optimizer_step(run: _Run, batch: Batch, epoch: int, stop: _StopRequest) -> _StepStats:
    """Forward, loss (mean over ranks, checked finite), backward, clip, update, schedule."""
    tc, ctx = run.tc, run.ctx
    batch = batch.to(ctx.device, non_blocking=True)
    batch = _augment(run, batch)
    generator = _goal_generator(tc.seed, run.step_index, ctx.rank)
    with _autocast(tc, ctx.device):
        result = step(run.train_model, batch, training=True, generator=generator)
    assert result.loss is not None
    loss = result.loss.total
    # Mean loss over ranks and any rank's stop request, in one all-reduce.
    stats = torch.stack(
        [
            loss.detach().float(),
            result.loss.nll.detach().float(),
            result.loss.ce.detach().float(),
            torch.tensor(float(stop.requested), device=loss.device),
        ]
    )
    stats = all_reduce_sum(stats, ctx).cpu()
    mean_loss = float(stats[0]) / ctx.world_size
    if not math.isfinite(mean_loss):
        raise _diverged(run, batch, epoch, mean_loss)
    run.optimizer.zero_grad(set_to_none=True)
    run.scaler.scale(loss).backward()
    grad_norm = math.nan
    if tc.grad_clip_norm > 0:
        run.scaler.unscale_(run.optimizer)
        grad_norm = float(torch.nn.utils.clip_grad_norm_(run.model.parameters(), tc.grad_clip_norm))
    run.scaler.step(run.optimizer)
    run.scaler.update()
    lr = float(run.scheduler.get_last_lr()[0])
    run.scheduler.step()
    if run.average is not None:
        run.average.update_parameters(run.model)
    run.step_index += 1
    run.final_loss = mean_loss
    return _StepStats(
        epoch=epoch,
        loss=mean_loss,
        nll=float(stats[1]) / ctx.world_size,
        ce=float(stats[2]) / ctx.world_size,
        lr=lr,
        grad_norm=grad_norm,
        stop_requested=bool(stats[3] > 0),
    )


def _diverged(run: _Run, batch: Batch, epoch: int, loss: float) -> TrainingDivergedError:
    ids = sorted(set(batch.scenario_ids))
    shown = ", ".join(ids[:8]) + (" ..." if len(ids) > 8 else "")
    kept = f"{run.last_path} (step {run.last_saved})" if run.last_saved >= 0 else "none yet"
    return TrainingDivergedError(
        f"loss is {loss} at step {run.step_index + 1} (epoch {epoch}, batch "
        f"{run.step_index % run.batches_per_epoch} of the epoch; scenarios {shown}); "
        "last good checkpoint: "
        f"{kept}. Lower train.lr or check the data."
    )


_NOT_SCALARS = ("split", "step", "epoch", "elapsed_s", "data_wait_s")


def _log_step(run: _Run, stats: _StepStats, log_lines: bool) -> None:
    """Every ``log_every`` steps (and the last): TensorBoard, ``metrics.jsonl``, a log line."""
    step_index = run.step_index
    if not run.ctx.is_main or (step_index % run.tc.log_every and step_index != run.total_steps):
        return
    elapsed, samples_per_s = run.elapsed_s(), run.samples_per_s()
    record: dict[str, Any] = {
        "split": "train",
        "step": step_index,
        "epoch": stats.epoch,
        "loss": stats.loss,
        "nll": stats.nll,
        "ce": stats.ce,
        "lr": stats.lr,
        "grad_norm": stats.grad_norm,
        "samples_per_s": samples_per_s,
        "data_wait_fraction": run.wait_s / elapsed,
        "elapsed_s": elapsed,
        "data_wait_s": run.wait_s,
    }
    for key, value in record.items():
        if key not in _NOT_SCALARS:
            run.writer.add_scalar(f"train/{key}", value, step_index)
    run.jsonl.write(record)
    run.text.write(
        f"step {step_index}/{run.total_steps} epoch {stats.epoch} loss {stats.loss:.4f} "
        f"lr {stats.lr:.3e} grad_norm {stats.grad_norm:.3f} {samples_per_s:.0f} samples/s"
    )
    if log_lines:
        log.info(
            "step %d/%d loss %.4f lr %.2e %.0f samples/s",
            step_index,
            run.total_steps,
            stats.loss,
            stats.lr,
            samples_per_s,
        )


def _after_step(run: _Run, stats: _StepStats, stop_after_step: int | None) -> None:
    """Validate and checkpoint when due; note why the run stops, if it does."""
    tc, step_index = run.tc, run.step_index
    if (
        tc.val_data
        and tc.validate_every
        and step_index % tc.validate_every == 0
        and step_index < run.total_steps
    ):
        # The steps are saved first: a failing validation must not lose them.
        _write_checkpoint(run, run.last_path)
        run.last_saved = step_index
        _run_validation(run)
    if step_index % tc.checkpoint_every == 0:  # (again after a validation: with its metrics)
        _write_checkpoint(run, run.last_path)
        run.last_saved = step_index
    if stats.stop_requested:
        run.stop_reason = "signal"
    elif stop_after_step is not None and step_index >= stop_after_step:
        run.stop_reason = "stop_after_step"


def _finish(run: _Run) -> TrainSummary:
    """Final validation and checkpoint, ``summary.json``."""
    elapsed = run.elapsed_s()
    # The checkpoint comes first: a failing end-of-run validation must not lose the steps.
    if run.last_saved != run.step_index or not run.last_path.is_file():
        _write_checkpoint(run, run.last_path)
    if run.stop_reason == "finished" and run.tc.val_data:
        _run_validation(run)
        _write_checkpoint(run, run.last_path)  # with the validation's metrics
    run.writer.flush()
    run.writer.close()
    summary = TrainSummary(
        run_dir=run.run_dir,
        step=run.step_index,
        total_steps=run.total_steps,
        last_checkpoint=run.last_path,
        best_checkpoint=run.best_path if run.best_path.is_file() else None,
        final_loss=run.final_loss,
        stop_reason=run.stop_reason,
        validation=run.last_val,
        samples_per_s=(run.step_index - run.start_step) * run.tc.batch_size / elapsed,
        data_wait_fraction=run.wait_s / elapsed,
    )
    if run.ctx.is_main:
        summary_text = json.dumps(json_safe(summary.to_dict()), indent=2, allow_nan=False)
        atomic_write_text(run.run_dir / "summary.json", summary_text + "\n")
        run.text.write(
            f"stopped ({run.stop_reason}) at step {run.step_index} of {run.total_steps}; "
            f"final loss {run.final_loss:.4f}; "
            f"best: {summary.best_checkpoint or 'none (no validation)'}"
        )
    return summary
