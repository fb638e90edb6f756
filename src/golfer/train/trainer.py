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
from torch.utils.data import Dataset

from golfer.atomic import atomic_write_text
from golfer.config import changed_keys, dump_yaml, to_dict
from golfer.data import Batch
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
        final_loss: training loss of the last step (NaN when no step ran).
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


def _goal_generator(seed: int, step_index: int, rank: int) -> torch.Generator:
    # One generator per (seed, step, rank): resumption needs no generator state.
    return torch.Generator().manual_seed((seed * 1_000_003 + step_index) * 4099 + rank)


def _autocast(config: TrainConfig, device: torch.device) -> AbstractContextManager[Any]:
    if device.type != "cuda" or config.amp == "off":
        return nullcontext()
    dtype = torch.bfloat16 if config.amp == "bf16" else torch.float16
    return torch.autocast(device_type="cuda", dtype=dtype)


def make_optimizer(model: torch.nn.Module, config: TrainConfig) -> torch.optim.AdamW:
    """AdamW with weight decay on weight matrices only (biases and norm scales are not decayed)."""
    decay = [p for p in model.parameters() if p.requires_grad and p.ndim >= 2]
    no_decay = [p for p in model.parameters() if p.requires_grad and p.ndim < 2]
    groups = [
        {"params": decay, "weight_decay": config.weight_decay},
        {"params": no_decay, "weight_decay": 0.0},
    ]
    beta1, beta2 = config.betas
    return torch.optim.AdamW(groups, lr=config.lr, betas=(beta1, beta2))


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

    def write(self, record: dict[str, Any]) -> None:
        if self.path is None:
            return
        with self.path.open("a") as fh:
            fh.write(json.dumps(record) + "\n")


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


def _train(
    config: ExperimentConfig,
    run_dir: Path,
    ctx: DistContext,
    resume: bool,
    stop_after_step: int | None,
    progress: bool,
    dataset: Dataset[Any] | None,
) -> TrainSummary:
    tc = config.train
    dev = ctx.device
    last_path = checkpoint_dir(run_dir) / LAST_NAME
    best_path = checkpoint_dir(run_dir) / BEST_NAME

    # --- resumption state, before anything is written --------------------------------------
    state: dict[str, Any] | None = None
    if resume:
        if not last_path.is_file():
            raise CheckpointError(f"{run_dir}: nothing to resume (no checkpoints/{LAST_NAME})")
        state = read_checkpoint(last_path)
        _check_resume_config(config, state)
    elif last_path.is_file():
        raise ConfigError(
            f"{run_dir} already holds a run ({last_path}); pass --resume {run_dir} to continue it "
            "or choose another --out"
        )

    if tc.cpu_threads:
        torch.set_num_threads(tc.cpu_threads)

    # --- data ------------------------------------------------------------------------------
    if dataset is None:
        dataset = open_train_dataset(config)
    if tc.val_data:
        from golfer.io import expand_paths

        try:
            expand_paths(tc.val_data)  # fail now, not after the first hours of training
        except GolferError as exc:
            raise DataError(f"train.val_data: {exc}") from None
    num_samples = len(dataset)  # type: ignore[arg-type]
    sampler = EpochBatchSampler(
        num_samples, tc.batch_size, seed=tc.seed, rank=ctx.rank, world_size=ctx.world_size
    )
    loader = make_train_loader(dataset, sampler, tc, dev)
    batches_per_epoch = sampler.batches_per_epoch
    total_steps = total_steps_of(tc, batches_per_epoch)

    # --- model, optimizer, schedule --------------------------------------------------------
    torch.manual_seed(tc.seed)
    np.random.seed(tc.seed % 2**32)  # noqa: NPY002 (the global generator other code may use)
    random.seed(tc.seed)
    model = GolferModel(config.model).to(dev)
    optimizer = make_optimizer(model, tc)
    scheduler = make_scheduler(optimizer, tc, total_steps)
    use_scaler = dev.type == "cuda" and tc.amp == "fp16"
    scaler = torch.amp.GradScaler("cuda", enabled=use_scaler)
    step_index = 0
    best_soft_map = -math.inf
    last_val: dict[str, float] = {}
    if state is not None:
        load_model_weights(model, state)
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        if "scaler" in state and use_scaler:
            scaler.load_state_dict(state["scaler"])
        restore_rng_state(state["rng"])
        step_index = int(state["step"])
        metrics = state.get("metrics") or {}
        best_soft_map = float(metrics.get("best_soft_map", -math.inf))
        last_val = {k: float(v) for k, v in metrics.items() if k != "best_soft_map"}
        saved_data = state.get("data") or {}
        if saved_data.get("num_samples", num_samples) != num_samples:
            log.warning(
                "the training data changed since the checkpoint (%s samples, now %d): "
                "the run continues, but not in the order an uninterrupted run would have seen",
                saved_data["num_samples"],
                num_samples,
            )
        log.info("resuming %s at step %d of %d", run_dir, step_index, total_steps)
    train_model: torch.nn.Module = model
    if ctx.distributed:
        train_model = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[dev.index] if dev.type == "cuda" else None
        )

    # --- outputs (rank 0) --------------------------------------------------------------------
    writer: ScalarWriter = NullWriter()
    jsonl = _JsonlLog(None)
    text = _TextLog(None)
    if ctx.is_main:
        run_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(run_dir / "config.yaml", dump_yaml(config))
        writer = open_writer(run_dir / "tb")
        jsonl = _JsonlLog(run_dir / "metrics.jsonl")
        text = _TextLog(run_dir / "train.log")
        started = (
            f"training on {dev} x{ctx.world_size}: {num_samples} samples, "
            f"{batches_per_epoch} steps/epoch, {total_steps} steps, global batch {tc.batch_size}"
        )
        log.info("%s", started)
        text.write(
            (f"resumed at step {step_index}; " if state is not None else "")
            + f"{started}; validation: {tc.val_data or 'none'}"
        )

    def checkpoint_state() -> dict[str, Any]:
        return {
            "config": to_dict(config),
            "step": step_index,
            "model": model.state_dict(),
            "optimizer": optimizer.state_dict(),
            "scheduler": scheduler.state_dict(),
            "scaler": scaler.state_dict(),
            "rng": capture_rng_state(),
            "metrics": {**last_val, "best_soft_map": best_soft_map},
            "world_size": ctx.world_size,
            # Implied by step and seed; stored to check that the data did not change on resume.
            "data": {
                "seed": tc.seed,
                "epoch": step_index // batches_per_epoch,
                "batch_in_epoch": step_index % batches_per_epoch,
                "batches_per_epoch": batches_per_epoch,
                "num_samples": num_samples,
            },
        }

    def write_checkpoint(path: Path) -> None:
        if ctx.is_main:
            save_checkpoint(path, checkpoint_state())
            text.write(f"step {step_index}: wrote {path}")
        barrier(ctx)

    def run_validation() -> None:
        nonlocal best_soft_map, last_val
        result: ValidationResult | None = validate(model, config, ctx, autocast=_autocast(tc, dev))
        if result is None:
            model.train()
            return
        last_val = result.to_dict()
        if ctx.is_main:
            for key, value in last_val.items():
                writer.add_scalar(f"val/{key}", value, step_index)
            if not isinstance(writer, NullWriter):
                log_prediction_pictures(writer, model, config, step_index, dev)
            jsonl.write({"split": "val", "step": step_index, **last_val})
            log.info("step %d validation: %s", step_index, result.format_line())
            text.write(f"step {step_index} validation: {result.format_line()}")
        model.train()
        if result.summary.get("soft_map", -math.inf) > best_soft_map:
            best_soft_map = result.summary["soft_map"]
            write_checkpoint(best_path)

    # --- the loop --------------------------------------------------------------------------
    bar: Progress[None] = Progress(
        total=total_steps,
        initial=step_index,
        desc="train",
        unit="step",
        enabled=ctx.is_main and progress,
    )
    start_step = step_index
    final_loss = math.nan
    stop_reason = "finished"
    wait_s = 0.0
    t_start = time.perf_counter()
    last_saved = step_index if state is not None else -1
    model.train()
    with _StopRequest() as stop:
        while step_index < total_steps and stop_reason == "finished":
            if stop_after_step is not None and step_index >= stop_after_step:
                stop_reason = "stop_after_step"
                break
            epoch, start_batch = divmod(step_index, batches_per_epoch)
            sampler.set_epoch(epoch, start_batch)
            batches: Iterator[Batch] = iter(loader)
            while True:
                t_fetch = time.perf_counter()
                batch = next(batches, None)
                if batch is None:
                    break
                wait_s += time.perf_counter() - t_fetch
                batch = batch.to(dev, non_blocking=True)
                generator = _goal_generator(tc.seed, step_index, ctx.rank)
                with _autocast(tc, dev):
                    result = step(train_model, batch, training=True, generator=generator)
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
                    ids = sorted(set(batch.scenario_id))
                    shown = ", ".join(ids[:8]) + (" ..." if len(ids) > 8 else "")
                    kept = f"{last_path} (step {last_saved})" if last_saved >= 0 else "none yet"
                    raise TrainingDivergedError(
                        f"loss is {mean_loss} at step {step_index + 1} (epoch {epoch}, batch "
                        f"{step_index % batches_per_epoch} of the epoch; scenarios {shown}); "
                        "last good checkpoint: "
                        f"{kept}. Lower train.lr or check the data."
                    )
                optimizer.zero_grad(set_to_none=True)
                scaler.scale(loss).backward()
                grad_norm = math.nan
                if tc.grad_clip_norm > 0:
                    scaler.unscale_(optimizer)
                    grad_norm = float(
                        torch.nn.utils.clip_grad_norm_(model.parameters(), tc.grad_clip_norm)
                    )
                scaler.step(optimizer)
                scaler.update()
                lr = float(scheduler.get_last_lr()[0])
                scheduler.step()
                step_index += 1
                final_loss = mean_loss

                # --- bookkeeping ----------------------------------------------------------
                elapsed = time.perf_counter() - t_start
                samples_per_s = (step_index - start_step) * tc.batch_size / max(elapsed, 1e-9)
                bar.update(1)
                bar.set_postfix(loss=f"{mean_loss:.3f}", samples_s=f"{samples_per_s:.0f}")
                if ctx.is_main and (step_index % tc.log_every == 0 or step_index == total_steps):
                    record: dict[str, Any] = {
                        "split": "train",
                        "step": step_index,
                        "epoch": epoch,
                        "loss": mean_loss,
                        "nll": float(stats[1]) / ctx.world_size,
                        "ce": float(stats[2]) / ctx.world_size,
                        "lr": lr,
                        "grad_norm": grad_norm,
                        "samples_per_s": samples_per_s,
                        "data_wait_fraction": wait_s / max(elapsed, 1e-9),
                        "elapsed_s": elapsed,
                        "data_wait_s": wait_s,
                    }
                    for key, value in record.items():
                        if key not in ("split", "step", "epoch", "elapsed_s", "data_wait_s"):
                            writer.add_scalar(f"train/{key}", value, step_index)
                    jsonl.write(record)
                    text.write(
                        f"step {step_index}/{total_steps} epoch {epoch} loss {mean_loss:.4f} "
                        f"lr {lr:.3e} grad_norm {grad_norm:.3f} {samples_per_s:.0f} samples/s"
                    )
                    if not (bar.enabled and bar.terminal):
                        log.info(
                            "step %d/%d loss %.4f lr %.2e %.0f samples/s",
                            step_index,
                            total_steps,
                            mean_loss,
                            lr,
                            samples_per_s,
                        )
                if tc.val_data and tc.validate_every and step_index % tc.validate_every == 0:
                    if step_index < total_steps:
                        run_validation()
                if step_index % tc.checkpoint_every == 0:
                    write_checkpoint(last_path)
                    last_saved = step_index
                if stats[3] > 0:
                    stop_reason = "signal"
                elif stop_after_step is not None and step_index >= stop_after_step:
                    stop_reason = "stop_after_step"
                if stop_reason != "finished" or step_index >= total_steps:
                    break
    bar.close()
    elapsed = time.perf_counter() - t_start

    # --- end of the run --------------------------------------------------------------------
    if stop_reason == "finished" and tc.val_data:
        run_validation()
    if last_saved != step_index or not last_path.is_file():
        write_checkpoint(last_path)
    writer.flush()
    writer.close()
    summary = TrainSummary(
        run_dir=run_dir,
        step=step_index,
        total_steps=total_steps,
        last_checkpoint=last_path,
        best_checkpoint=best_path if best_path.is_file() else None,
        final_loss=final_loss,
        stop_reason=stop_reason,
        validation=last_val,
        samples_per_s=(step_index - start_step) * tc.batch_size / max(elapsed, 1e-9),
        data_wait_fraction=wait_s / max(elapsed, 1e-9),
    )
    if ctx.is_main:
        atomic_write_text(run_dir / "summary.json", json.dumps(summary.to_dict(), indent=2) + "\n")
        text.write(
            f"stopped ({stop_reason}) at step {step_index} of {total_steps}; "
            f"final loss {final_loss:.4f}; best: {summary.best_checkpoint or 'none (no validation)'}"
        )
    return summary
