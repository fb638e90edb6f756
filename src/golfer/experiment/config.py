"""The experiment configuration: features, model and training in one frozen, YAML-backed record.

A run is fully described by an :class:`ExperimentConfig`. ``golfer train`` builds it from a YAML
file (or a named preset) plus ``key=value`` overrides, saves the resolved form as
``RUN_DIR/config.yaml`` and stores it in every checkpoint, so that a checkpoint alone rebuilds its
model and its feature pipeline.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from golfer.config import check, from_dict, load_yaml, merge_overrides, to_dict
from golfer.data import FeatureConfig
from golfer.errors import ConfigError
from golfer.model import ModelConfig, model_preset

Schedule = Literal["cosine", "linear", "constant"]
Amp = Literal["off", "bf16", "fp16"]


@dataclass(frozen=True)
class TrainConfig:
    """How to train.

    Attributes:
        train_cache: directory of a cache written by ``golfer preprocess``.
        val_data: glob or path of scenario TFRecords for validation with the challenge metrics
            (features are built on the fly with the experiment's feature config); ``None`` skips
            validation.
        val_max_scenarios: validate on at most this many scenarios of ``val_data`` (0: all).
        batch_size: global batch size (samples per optimizer step, over all ranks); under DDP
            each of W ranks takes ``batch_size / W``, so a recipe means the same on any world size.
        val_batch_size: samples per validation forward pass and rank.
        lr: peak learning rate (AdamW).
        weight_decay: AdamW weight decay, applied to weight matrices only (not biases or norms).
        betas: AdamW betas.
        warmup_steps: linear warm-up from 0 to ``lr`` over this many steps.
        schedule: decay after warm-up to ``min_lr_ratio * lr`` at the last step.
        min_lr_ratio: final learning rate as a fraction of ``lr``.
        max_steps: optimizer steps of the whole run; exactly one of ``max_steps`` and ``epochs``.
        epochs: length of the run in passes over the training cache (may be fractional).
        grad_clip_norm: clip the global gradient norm to this value (0 disables).
        amp: mixed precision on GPU (``bf16`` or ``fp16`` with loss scaling); CPU runs always
            use float32.
        seed: seeds model initialisation, data order (by seed and epoch) and goal masking.
        num_workers: DataLoader worker processes per rank.
        cpu_threads: intra-op CPU threads of each rank (``torch.set_num_threads``); 0 keeps
            torch's default (all cores). Small models on few shared cores run faster with 1.
        checkpoint_every: write ``checkpoints/last.pt`` every this many steps (and at the end).
        validate_every: validate every this many steps (0: only at the end).
        val_pictures: at each validation, pictures of the predictions of this many validation
            scenarios go to TensorBoard (``val/prediction_*``; needs the viz extra).
        log_every: log loss, learning rate and throughput every this many steps.
        stationary_keep_fraction: the fraction of the cache's stationary samples (targets that
            end their future within ``stationary_radius_m`` of where they are now: parked and
            waiting agents) that training keeps (a fixed subset, drawn with a generator seeded
            by ``seed``); 1 keeps all. With ``--all-agents`` caches of SUMO data two thirds of
            the vehicle samples are stationary, while the benchmark's targets never are parked:
            leaving most of them out spends the budget on the motion that is evaluated.
        stationary_radius_m: the future displacement below which a sample counts as stationary.
        type_balance: exponent a of the per-type resampling of the kept samples: type t's
            share of an epoch goes from its count n_t to ``n_t^(1-a)`` (0 keeps the cache's
            mix; 1 gives vehicles, pedestrians and cyclists equal shares). The metrics
            average over the three types, while a SUMO cache holds several times more vehicle
            samples than cyclist ones; the rarer types' samples are repeated (a fixed pattern
            drawn with ``seed``), the common type's are kept once.
        mirror_prob: the probability that a training sample is replaced by its mirror image
            across its agent frame's x axis (:func:`golfer.data.augment.mirror_batch`; drawn
            per sample and step with a generator seeded by ``seed``); 0 never mirrors.
        ema_decay: keep an exponential moving average of the weights with this decay per step
            (0: none); validation, ``best.pt`` and every prediction use the average, the
            optimizer continues from its own weights. A noisy small-batch run ends nearer the
            minimum it circles, and seeds differ less.
    """

    train_cache: str = ""
    val_data: str | None = None
    val_max_scenarios: int = 200
    batch_size: int = 32
    val_batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 0.01
    betas: tuple[float, ...] = (0.9, 0.999)
    warmup_steps: int = 100
    schedule: Schedule = "cosine"
    min_lr_ratio: float = 0.01
    max_steps: int | None = 1000
    epochs: float | None = None
    grad_clip_norm: float = 1.0
    amp: Amp = "bf16"
    seed: int = 0
    num_workers: int = 2
    cpu_threads: int = 0
    checkpoint_every: int = 500
    validate_every: int = 0
    val_pictures: int = 2
    log_every: int = 10
    stationary_keep_fraction: float = 1.0
    stationary_radius_m: float = 0.5
    type_balance: float = 0.0
    ema_decay: float = 0.0
    mirror_prob: float = 0.0

    def __post_init__(self) -> None:
        check(self.val_max_scenarios >= 0, "val_max_scenarios must be >= 0")
        check(self.batch_size >= 1, "batch_size must be >= 1")
        check(self.val_batch_size >= 1, "val_batch_size must be >= 1")
        check(self.lr >= 0, "lr must be >= 0")
        check(self.weight_decay >= 0, "weight_decay must be >= 0")
        check(
            len(self.betas) == 2 and all(0.0 <= b < 1.0 for b in self.betas),
            "betas must be two numbers in [0, 1)",
        )
        check(self.warmup_steps >= 0, "warmup_steps must be >= 0")
        check(0.0 <= self.min_lr_ratio <= 1.0, "min_lr_ratio must be in [0, 1]")
        check(
            (self.max_steps is None) != (self.epochs is None),
            "set exactly one of max_steps and epochs (the other to null)",
        )
        check(self.max_steps is None or self.max_steps >= 0, "max_steps must be >= 0")
        if self.max_steps is not None:
            check_warmup(self.warmup_steps, self.max_steps)
        check(self.epochs is None or self.epochs > 0, "epochs must be > 0")
        check(self.grad_clip_norm >= 0, "grad_clip_norm must be >= 0 (0 disables clipping)")
        check(self.num_workers >= 0, "num_workers must be >= 0")
        check(self.cpu_threads >= 0, "cpu_threads must be >= 0 (0: torch's default)")
        check(self.checkpoint_every >= 1, "checkpoint_every must be >= 1")
        check(self.validate_every >= 0, "validate_every must be >= 0")
        check(self.val_pictures >= 0, "val_pictures must be >= 0")
        check(self.log_every >= 1, "log_every must be >= 1")
        check(
            0.0 <= self.stationary_keep_fraction <= 1.0,
            "stationary_keep_fraction must be in [0, 1]",
        )
        check(self.stationary_radius_m >= 0, "stationary_radius_m must be >= 0")
        check(0.0 <= self.type_balance <= 1.0, "type_balance must be in [0, 1]")
        check(0.0 <= self.ema_decay < 1.0, "ema_decay must be in [0, 1) (0: no average)")
        check(0.0 <= self.mirror_prob <= 1.0, "mirror_prob must be in [0, 1]")


def check_warmup(warmup_steps: int, total_steps: int) -> None:
    """Refuse a warm-up that does not end before the run does (it would end at the peak lr)."""
    if warmup_steps == 0 or total_steps == 0 or warmup_steps < total_steps:
        return
    raise ConfigError(
        f"warmup_steps ({warmup_steps}) must be below the run's {total_steps} steps, else "
        "training ends at the peak learning rate without decaying; lower it, e.g. "
        f"train.warmup_steps={total_steps // 10}"
    )


@dataclass(frozen=True)
class ExperimentConfig:
    """Everything a run needs: the feature pipeline, the model and the training recipe."""

    features: FeatureConfig = field(default_factory=FeatureConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    train: TrainConfig = field(default_factory=TrainConfig)


QUALITY_STEPS = 6000
"""Training budget of the CPU recipe in steps (192,000 samples, about 3.5 epochs of the quality
benchmark's training cache): the quality benchmark's ``golfer`` row (``bench/quality.py``).
2 threads, batches built in the training process: 6000 steps took 545-591 s a seed on the idle
2-core machine of 2026-12-23 evening (5 seeds on simulator 8a0a089's data: soft mAP 1.46x and
minADE 0.43x constant velocity's), 423-494 s on that of 2026-12-20 and 724-859 s on a slower
one; machines of earlier sessions took 2-3 times longer a step (docs/quality.md gives each
cell's wall time and the host's CPU steal)."""


# The CPU recipe (issue 11; docs/quality.md has the measurements behind each choice):
# - goal conditioning read per sample: the per-state reading shows a goal state in
#   practically every training sample, a case inference never sees;
# - means as offsets from the constant-velocity extrapolation, scales starting at 2 m and
#   inputs scaled to order 1: a fresh network starts at the baseline with an NLL of a few
#   nats instead of hundreds, and the loss no longer spikes after warm-up;
# - 10 road points per polyline at stride 4 (the same 40 m of road as 20 at stride 2):
#   1.5x the training samples/s at the same quality per step;
# - the anchor moves at the mean velocity of the last 5 history steps: perception noise
#   on the current velocity no longer steers every mode;
# - Laplace likelihood: the NLL grows linearly with the error, so a sample far from every
#   mode no longer spikes the loss late in training, and minADE improves (an L1 fit);
# - 80% of the stationary samples (parked and waiting agents, two thirds of the vehicles
#   of an --all-agents cache of SUMO data) left out: the evaluated targets move;
# - lr 3e-3 (better than 2e-3 on both soft mAP and minADE in the exploration cells);
# - the decoder 64 wide and the cache's mix of object types: 256-wide branches with equal
#   type shares, chosen on single seeds, were behind on both means over 3 seeds (the
#   `wide_decoder_type_balance` row of docs/quality.md);
# - both cores for the one training process and 6000 steps: 2 threads take 85 ms a step
#   against 113 for 1 (bench/train_speed.py --quick, 2026-12-20), and a lone run of 4000
#   steps took 273-289 s, so 6000 fit the 10-minute budget; more steps were the largest
#   gain measured: 2000 -> 4000 steps took minADE from 1.66 to 1.56 m and soft mAP from
#   0.258 to 0.267 (5 seeds; the `steps_4000_two_threads` row of docs/quality.md);
#   no loader worker: it takes CPU from the two compute threads, and the same batches
#   built in the training process are 1.09x faster (bench/train_speed.py);
# - no mirror augmentation (train.mirror_prob 0): on right-hand SUMO traffic half the
#   samples mirrored gave soft mAP 0.259 against 0.271 at 4000 steps on 1 thread (the
#   `steps_4000_mirror` row against `steps_4000`);
# - no weight average (train.ema_decay 0): over 3 seeds an average with decay 0.998 was
#   level on soft mAP and 0.08 +- 0.07 m behind on minADE against the optimizer's own
#   weights of the same runs (the `ema_0998` row of docs/quality.md).
# Pre-norm Match: on the demo's validation split it gave minADE 1.91 m against 2.33 m for
# the paper's raw-token Match (both 600 steps, seed 0; `golfer demo`, docs/benchmarks.md);
# over 3 seeds at the ablation budget the two are not distinguishable (docs/ablations.md).
def _demo() -> ExperimentConfig:
    return ExperimentConfig(
        features=FeatureConfig(
            max_agents=16,
            max_polylines=64,
            points_per_polyline=10,
            road_point_stride=4,
            agent_radius_m=60.0,
            road_radius_m=60.0,
        ),
        model=model_preset(
            "small",
            match_normalized=True,
            goal_mask_unit="sample",
            trajectory_anchor="constant_velocity",
            initial_scale_m=2.0,
            position_scale_m=20.0,
            velocity_scale_mps=10.0,
            anchor_velocity_steps=5,
            likelihood="laplace",
        ),
        train=TrainConfig(
            lr=3e-3,
            warmup_steps=50,
            max_steps=QUALITY_STEPS,
            num_workers=0,
            cpu_threads=2,
            checkpoint_every=200,
            log_every=20,
            amp="off",
            stationary_keep_fraction=0.2,
        ),
    )


def _womd_8gpu() -> ExperimentConfig:
    # The default features and the default (bf16) precision are the recipe's.
    return ExperimentConfig(
        model=model_preset("base"),
        train=TrainConfig(
            batch_size=512,
            lr=2e-3,
            warmup_steps=1000,
            max_steps=None,
            epochs=30.0,
            num_workers=6,
            checkpoint_every=1000,
            validate_every=5000,
            val_max_scenarios=2000,
            log_every=50,
        ),
    )


_PRESETS = {"demo": _demo, "womd_8gpu": _womd_8gpu}
PRESET_NAMES = tuple(_PRESETS)


def experiment_preset(name: str) -> ExperimentConfig:
    """A named experiment: ``demo`` (small model, minutes on CPU) or ``womd_8gpu`` (WOMD recipe)."""
    try:
        return _PRESETS[name]()
    except KeyError:
        raise ConfigError(f"unknown preset {name!r} (known: {', '.join(PRESET_NAMES)})") from None


def experiment_from_dict(data: dict[str, Any], overrides: Sequence[str] = ()) -> ExperimentConfig:
    """Strict build from a nested mapping plus ``key=value`` overrides (errors name the key)."""
    return from_dict(ExperimentConfig, merge_overrides(data, overrides))


def load_experiment_config(source: str | Path, overrides: Sequence[str] = ()) -> ExperimentConfig:
    """Config from a YAML file, or from a preset name (``demo``), plus ``key=value`` overrides.

    Values missing from the file take the dataclass defaults; unknown keys and bad values raise
    :class:`~golfer.errors.ConfigError` naming the dotted key and, for files, the file.
    """
    text = str(source)
    if text in _PRESETS and not Path(text).is_file():
        return experiment_from_dict(to_dict(experiment_preset(text)), overrides)
    path = Path(text)
    if not path.is_file():
        raise ConfigError(
            f"{path}: config file not found (or use a preset: {', '.join(PRESET_NAMES)})"
        )
    data = load_yaml(path)
    try:
        experiment_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    try:
        return experiment_from_dict(data, overrides)
    except ConfigError as exc:
        # The file alone is valid, so the overrides are at fault.
        raise ConfigError(f"{path} with overrides {' '.join(overrides)}: {exc}") from None
