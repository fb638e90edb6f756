"""Learning quality: named variants trained for a fixed budget on a fixed SUMO benchmark, over seeds.

The benchmark data is simulated once into ``bench/data/quality/`` (ignored by git) and stamped
with what produced it (the simulator's source and the data spec below); a changed simulator or
spec regenerates it, and shards already simulated are kept while it is being built. Training
windows come from many networks (25 windows each, a start every 3 s); validation windows use the
simulator's defaults (10 non-overlapping windows per network), so the validation split spans
many road networks no training scenario has seen.

Every cell (variant x seed) trains the variant's experiment from scratch for its fixed budget in
optimizer steps (not in seconds, so a cell means the same on a loaded machine), predicts the
validation split, evaluates it with :mod:`golfer.metrics` and is written to the results file as
soon as it ends. A rerun keeps the cells already there of the same data (cells of other data are
dropped from the file: figures of two simulators never mix) and runs the missing
ones; ``--variants`` / ``--seeds`` rerun exactly the cells named.

    python bench/quality.py [--quick] [--variants golfer,constant_velocity] [--seeds 0,1,2]

Writes ``bench/results/quality.json`` ({"variants": {NAME: {"seeds", "mean", "std",
"per_seed"}}}, stamped with commit, machine and command) and ``docs/quality.md``; the last line
of stdout is one JSON object (the means and the targets of the issue). ``--quick`` (under a
minute) runs a tiny data set and budget into a temporary folder and touches neither file.

Variants live in :data:`VARIANTS`; add one with :func:`register` (a name, a description and a
function returning the :class:`~golfer.train.ExperimentConfig`, or ``None`` for the baseline).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import os
import platform
import resource
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from statistics import median
from typing import Any

REPO = Path(__file__).resolve().parents[1]
DATA_DIR = REPO / "bench" / "data" / "quality"
RESULTS = REPO / "bench" / "results" / "quality.json"
EXPLORE_RESULTS = REPO / "bench" / "results" / "quality_explore.jsonl"
EARLIER_RESULTS = REPO / "bench" / "results" / "quality_before_issue16_sim.json"
"""The results of the benchmark's data before issue 16's second simulator round: the rows the
recipe was chosen with, kept where the current data has not rerun them."""
DOC = REPO / "docs" / "quality.md"
DEFAULT_SEEDS = (0, 1, 2)
QUICK_STEPS = 10
METRIC_KEYS = ("soft_map", "map", "min_ade", "min_fde", "miss_rate", "overlap_rate")
SPIKE_FACTOR = 5.0
SPIKE_WINDOW = 100


# --- data -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DataSpec:
    """The benchmark's simulated data: counts, window options and seeds of both splits."""

    train_scenarios: int = 1500
    train_windows_per_network: int = 25
    train_window_stride_steps: int = 30
    val_scenarios: int = 250
    val_windows_per_network: int | None = None  # the simulator's default
    val_window_stride_steps: int | None = None
    seed: int = 1000


FULL_DATA = DataSpec()
QUICK_DATA = DataSpec(
    train_scenarios=10,
    train_windows_per_network=10,
    val_scenarios=4,
    val_windows_per_network=4,
    val_window_stride_steps=30,
    seed=7,
)


def simulator_fingerprint() -> str:
    """Hash of the simulator's source files (their contents, in name order)."""
    import golfer.sim

    digest = hashlib.sha256()
    for path in sorted(Path(golfer.sim.__file__).parent.glob("*.py"), key=lambda p: p.name):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def data_stamp(spec: DataSpec) -> dict[str, Any]:
    """What the data depends on: the spec and the simulator's source."""
    return {"spec": dataclasses.asdict(spec), "simulator": simulator_fingerprint()}


def prepare_data(root: Path, spec: DataSpec, workers: int, log: Callable[[str], None]) -> str:
    """Simulate (or keep) both splits under ``root``; return the data stamp's hash."""
    from golfer.sim import simulate

    stamp = data_stamp(spec)
    key = hashlib.sha256(json.dumps(stamp, sort_keys=True).encode()).hexdigest()[:12]
    stamp_path = root / "stamp.json"
    if stamp_path.is_file() and json.loads(stamp_path.read_text()).get("key") != key:
        log(f"[quality] {root}: made by another simulator or spec; simulating it again")
        shutil.rmtree(root)
    root.mkdir(parents=True, exist_ok=True)
    # The stamp goes first: shards kept on a rerun are then known to come from this stamp.
    stamp_path.write_text(json.dumps({"key": key, **stamp}, indent=2) + "\n")
    for split, folder, n, wpn, stride, seed in (
        (
            "training",
            "train",
            spec.train_scenarios,
            spec.train_windows_per_network,
            spec.train_window_stride_steps,
            spec.seed,
        ),
        (
            "validation",
            "val",
            spec.val_scenarios,
            spec.val_windows_per_network,
            spec.val_window_stride_steps,
            spec.seed + 1,
        ),
    ):
        t0 = time.perf_counter()
        summary = simulate(
            root / folder,
            n,
            split=split,
            seed=seed,
            workers=workers,
            progress=False,
            windows_per_network=wpn,
            window_stride_steps=stride,
            keep_existing=True,
        )
        log(
            f"[quality] {split}: {summary.num_scenarios} scenarios ({time.perf_counter() - t0:.0f} s)"
        )
    return key


def prepare_cache(root: Path, features: Any, workers: int) -> Path:
    """The training cache of ``features`` (every agent with a future is a sample)."""
    from golfer.config import to_dict
    from golfer.data import preprocess

    key = hashlib.sha256(json.dumps(to_dict(features), sort_keys=True).encode()).hexdigest()[:12]
    cache = root / "cache" / key
    preprocess(
        str(root / "train" / "*"),
        cache,
        features,
        split="training",
        all_agents=True,
        workers=workers,
        progress=False,
    )
    return cache


# --- variants ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Variant:
    """A row of the benchmark.

    Attributes:
        name: key in the results file.
        description: one line for the docs.
        experiment: the experiment to train (its ``train.max_steps`` is the budget); ``None``
            for the constant-velocity baseline.
    """

    name: str
    description: str
    experiment: Callable[[], Any] | None


VARIANTS: dict[str, Variant] = {}


def register(variant: Variant) -> Variant:
    """Add ``variant`` to :data:`VARIANTS` (names are unique)."""
    if variant.name in VARIANTS:
        raise ValueError(f"variant {variant.name!r} is already registered")
    VARIANTS[variant.name] = variant
    return variant


def recipe(train: dict[str, Any] | None = None, **model_overrides: Any) -> Callable[[], Any]:
    """The ``demo`` experiment (the CPU recipe, at its budget), model fields (keywords) and
    ``train`` fields overridden."""

    def build() -> Any:
        from golfer.train import experiment_preset

        config = experiment_preset("demo")
        if model_overrides:
            config = dataclasses.replace(
                config, model=dataclasses.replace(config.model, **model_overrides)
            )
        if train:
            config = dataclasses.replace(config, train=dataclasses.replace(config.train, **train))
        return config

    return build


register(Variant("constant_velocity", "constant-velocity baseline (golfer.baseline)", None))
register(
    Variant("golfer", "the CPU recipe (`experiment_preset('demo')`, configs/demo.yaml)", recipe())
)
register(
    Variant(
        "goal_per_state",
        "goal conditioning read per state (85% of future states masked, then one kept)",
        recipe(goal_mask_unit="state"),
    )
)
register(
    Variant(
        "goal_per_sample",
        "goal conditioning read per sample (85% of samples fully masked, the others show one state)",
        recipe(goal_mask_unit="sample"),
    )
)
register(Variant("goal_off", "no goal conditioning", recipe(goal_enabled=False)))
register(
    Variant(
        "gaussian",
        "bivariate Gaussian likelihood instead of Laplace (the earlier recipe's)",
        recipe(likelihood="gaussian"),
    )
)
register(
    Variant(
        "anchor_current_velocity",
        "constant-velocity anchor at the current velocity instead of the last 5 steps' mean",
        recipe(anchor_velocity_steps=1),
    )
)
register(
    Variant(
        "all_samples",
        "every training sample, the stationary ones included",
        recipe(train={"stationary_keep_fraction": 1.0}),
    )
)

register(
    Variant(
        "previous_recipe",
        "the recipe of 2026-12-16 (decoder 64 wide, the cache's type mix; 1800 steps on 1 thread)",
        recipe(
            decoder_hidden_dim=64,
            train={"type_balance": 0.0, "max_steps": 1800, "cpu_threads": 1, "ema_decay": 0.0},
        ),
    )
)
register(
    Variant(
        "ema_0998",
        "the recipe with a weight average (`train.ema_decay: 0.998`) for prediction",
        recipe(train={"ema_decay": 0.998}),
    )
)
register(
    Variant(
        "steps_2600",
        "the recipe for 2600 steps instead of 2000 (about 12 minutes a seed: over the budget), "
        "with the weight average of `ema_0998`",
        recipe(train={"max_steps": 2600, "ema_decay": 0.998}),
    )
)
register(
    Variant(
        "steps_4000",
        "the recipe for 4000 steps instead of 2000, on 1 thread (cells run two at a time)",
        recipe(train={"max_steps": 4000, "cpu_threads": 1}),
    )
)
register(
    Variant(
        "steps_4000_two_threads",
        "the recipe of 766cadb: 4000 steps on 2 threads, one cell at a time (the `golfer` row "
        "until the recipe moved to 6000 steps)",
        recipe(train={"max_steps": 4000, "cpu_threads": 2}),
    )
)
register(
    Variant(
        "steps_4000_mirror",
        "`steps_4000` with half the training samples mirrored (`train.mirror_prob: 0.5`)",
        recipe(train={"max_steps": 4000, "cpu_threads": 1, "mirror_prob": 0.5}),
    )
)
register(
    Variant(
        "wide_decoder_type_balance",
        "decoder branches 256 wide and equal type shares (`train.type_balance: 1`): the recipe "
        "of b3e3cc2 (1800 steps on 1 thread)",
        recipe(
            decoder_hidden_dim=256,
            train={"type_balance": 1.0, "max_steps": 1800, "cpu_threads": 1, "ema_decay": 0.0},
        ),
    )
)
register(
    Variant(
        "endpoint_assignment",
        "the loss trains the mode closest at the endpoint (`model.mode_assignment: fde`)",
        recipe(mode_assignment="fde"),
    )
)


# --- one cell ---------------------------------------------------------------------------------


def count_loss_spikes(losses: list[float], warmup_steps: int, floor: float) -> int:
    """Steps after warm-up whose loss exceeds ``SPIKE_FACTOR`` x the running median (of the
    previous ``SPIKE_WINDOW`` steps), both measured from ``floor``, the loss's lower bound
    (:func:`golfer.model.nll_floor`; the CE is >= 0).

    The issue's "no step's loss exceeds 5x the running median" needs a loss that is positive:
    an NLL is one only up to its additive constants (units, log 2 pi) and can be negative, where
    5x its median is no threshold at all. Measured from its lower bound, the loss is >= 0 and
    the ratio means the same whatever the constants.
    """
    excess = [x - floor for x in losses]
    spikes = 0
    for i in range(max(warmup_steps, 1), len(excess)):
        if excess[i] > SPIKE_FACTOR * median(excess[max(0, i - SPIKE_WINDOW) : i]):
            spikes += 1
    return spikes


def count_loss_spikes_abs_median(losses: list[float], warmup_steps: int) -> int:
    """The earlier count (kept for comparison): steps after warm-up with ``loss - median >
    (SPIKE_FACTOR - 1) |median|`` over the previous ``SPIKE_WINDOW`` steps. It equals "5x the
    median" for a positive median, but for a median near 0 it flags ordinary noise, and it
    depends on the NLL's additive constants."""
    spikes = 0
    for i in range(max(warmup_steps, 1), len(losses)):
        m = median(losses[max(0, i - SPIKE_WINDOW) : i])
        if losses[i] - m > (SPIKE_FACTOR - 1.0) * abs(m):
            spikes += 1
    return spikes


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _host_cpu_ticks() -> tuple[int, int]:
    """(steal, total) clock ticks of all CPUs since boot (``/proc/stat``; (0, 0) elsewhere)."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except OSError:
        return 0, 0
    ticks = [int(x) for x in fields[:8]]
    return (ticks[7] if len(ticks) > 7 else 0), sum(ticks)


def steal_fraction(before: tuple[int, int], after: tuple[int, int]) -> float:
    """The share of the CPUs' time between two :func:`_host_cpu_ticks` readings that the
    hypervisor gave to other guests (0 where unknown): a shared host's cores run our threads
    only ``1 - steal`` of the wall time."""
    total = after[1] - before[1]
    return (after[0] - before[0]) / total if total > 0 else 0.0


def _train_cell(config: Any, cache: Path, seed: int, work: Path) -> tuple[Any, dict[str, Any]]:
    from golfer.model import nll_floor
    from golfer.train import load_checkpoint, train

    steps = config.train.max_steps
    tc = dataclasses.replace(
        config.train,
        train_cache=str(cache),
        val_data=None,
        seed=seed,
        log_every=1,
        checkpoint_every=max(steps, 1),
        validate_every=0,
    )
    config = dataclasses.replace(config, train=tc)
    run = work / "run"
    if run.exists():
        shutil.rmtree(run)
    t0, cpu0, ticks0 = time.perf_counter(), _cpu_seconds(), _host_cpu_ticks()
    summary = train(config, run, device="cpu", progress=False)
    wall, cpu = time.perf_counter() - t0, _cpu_seconds() - cpu0
    steal = steal_fraction(ticks0, _host_cpu_ticks())
    records = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
    losses = [r["loss"] for r in records if r["split"] == "train"]
    mc = config.model
    floor = nll_floor(mc.likelihood, mc.min_scale_m, mc.max_correlation)
    extra = {
        "train_wall_s": wall,
        # CPU seconds of the training process (its threads; DataLoader workers not counted):
        # about the wall time of the same run on an unloaded machine with a core per process.
        "train_cpu_s": cpu,
        # The host's CPU steal over the training (a shared virtual machine): the wall time a
        # lone run would take on 2 dedicated cores is about train_wall_s * (1 - this).
        "train_steal_fraction": steal,
        "train_samples_per_s": summary.step * tc.batch_size / max(wall, 1e-9),
        "train_cpu_threads": tc.cpu_threads,
        "train_steps": summary.step,
        "train_samples": summary.step * tc.batch_size,
        "loss_spikes": count_loss_spikes(losses, tc.warmup_steps, floor),
        "loss_spikes_abs_median": count_loss_spikes_abs_median(losses, tc.warmup_steps),
        "loss_floor": floor,
        "final_loss": summary.final_loss,
        "max_loss_after_warmup": max(losses[tc.warmup_steps :], default=math.nan),
        "max_grad_norm_after_warmup": max(
            (r["grad_norm"] for r in records[tc.warmup_steps :] if r["split"] == "train"),
            default=math.nan,
        ),
    }
    return load_checkpoint(summary.last_checkpoint), extra


def cell_checkpoint(root: Path, benchmark: str, name: str, seed: int) -> Path:
    """Where the cell (``name``, ``seed``) of ``benchmark`` (its results file's stem) on the
    data folder ``root`` keeps its final checkpoint (the ensemble rows read them)."""
    return root / "checkpoints" / benchmark / f"{name}-{seed}.pt"


def evaluate_cell(predictions: Any, val: str) -> dict[str, Any]:
    """The metric summary (``M`` of the issue, without the cost keys) of ``predictions``."""
    from golfer.constants import MAX_TRAJECTORIES
    from golfer.io import read_scenarios
    from golfer.metrics import evaluate_predictions

    result = evaluate_predictions(
        predictions.sorted_by_score(MAX_TRAJECTORIES), read_scenarios(val)
    )
    summary: dict[str, Any] = result.summary.to_dict()
    return summary


def _optimizer_weights(checkpoint: Any) -> Any:
    """``checkpoint`` with the optimizer's own weights in place of their average."""
    from golfer.experiment.checkpoint import load_model_weights
    from golfer.model import GolferModel

    model = GolferModel(checkpoint.config.model)
    load_model_weights(model, checkpoint.state, "train_weights")
    return dataclasses.replace(checkpoint, model=model.eval())


def run_cell(
    variant: Variant,
    seed: int,
    root: Path,
    workers: int,
    work: Path,
    *,
    max_steps: int | None = None,
    keep_checkpoint: Path | None = None,
) -> dict[str, Any]:
    """Train (unless the baseline), predict and evaluate one cell; the M dict of the issue.

    ``max_steps`` replaces the variant's budget (``--quick``, exploration). With a weight
    average (``train.ema_decay``) the optimizer's own weights are evaluated too, under
    ``without_average``: the same run with and without the average, a paired comparison.
    The final checkpoint is copied to ``keep_checkpoint`` (see :func:`cell_checkpoint`).
    """
    from golfer.predict import predict_baseline, predict_checkpoints

    val = str(root / "val" / "*")
    load_before = os.getloadavg()
    if variant.experiment is None:
        t0 = time.perf_counter()
        predictions = predict_baseline(val).predictions
        extra: dict[str, Any] = {
            "train_wall_s": 0.0,
            "train_samples_per_s": 0.0,
            "loss_spikes": 0,
            "predict_wall_s": time.perf_counter() - t0,
        }
    else:
        config = variant.experiment()
        if max_steps is not None:
            tc = dataclasses.replace(
                config.train,
                max_steps=max_steps,
                warmup_steps=min(config.train.warmup_steps, max_steps // 10),
            )
            config = dataclasses.replace(config, train=tc)
        cache = prepare_cache(root, config.features, workers)
        checkpoint, extra = _train_cell(config, cache, seed, work)
        if keep_checkpoint is not None:
            keep_checkpoint.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(checkpoint.path, keep_checkpoint)
        t0 = time.perf_counter()
        predictions = predict_checkpoints([checkpoint], val).predictions
        extra["predict_wall_s"] = time.perf_counter() - t0
        extra["parameters"] = sum(p.numel() for p in checkpoint.model.parameters())
        if "train_weights" in checkpoint.state:
            raw = predict_checkpoints([_optimizer_weights(checkpoint)], val).predictions
            extra["without_average"] = evaluate_cell(raw, val)
    cell = evaluate_cell(predictions, val)
    cell.update(extra)
    cell["load_average_1m"] = [load_before[0], os.getloadavg()[0]]
    return cell


# --- results ----------------------------------------------------------------------------------


def _numeric_tree(cells: list[dict[str, Any]], reduce: Callable[[list[float]], float]) -> Any:
    first = cells[0]
    if isinstance(first, dict):
        return {
            k: _numeric_tree([c[k] for c in cells], reduce)
            for k in first
            if all(isinstance(c, dict) and k in c for c in cells)
        }
    if isinstance(first, list):
        return [reduce([float(c[i]) for c in cells]) for i in range(len(first))]
    if isinstance(first, (int, float)) and not isinstance(first, bool):
        return reduce([float(c) for c in cells])
    return first


def _mean(xs: list[float]) -> float:
    return sum(xs) / len(xs)


def _std(xs: list[float]) -> float:
    """Sample standard deviation (0 for one value)."""
    if len(xs) < 2:
        return 0.0
    m = _mean(xs)
    return math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))


def summarise(cells: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """{"seeds", "mean", "std", "per_seed"} of one variant's cells (keyed by seed)."""
    seeds = sorted(cells, key=int)
    per_seed = [cells[s] for s in seeds]
    return {
        "seeds": [int(s) for s in seeds],
        "mean": _numeric_tree(per_seed, _mean),
        "std": _numeric_tree(per_seed, _std),
        "per_seed": per_seed,
    }


def load_results(path: Path) -> dict[str, Any]:
    if path.is_file():
        return json.loads(path.read_text())
    return {"cells": {}}


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            # The bench's own outputs do not make the code dirty (a cell run beside another
            # one finds them modified).
            [
                "git",
                "-C",
                str(REPO),
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                ".",
                ":!bench/results",
                ":!docs/quality.md",
            ],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return out + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine() -> str:
    import torch

    return (
        f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPU cores, "
        f"{'GPU ' + torch.cuda.get_device_name(0) if torch.cuda.is_available() else 'no GPU'}; "
        f"Python {platform.python_version()}, torch {torch.__version__}"
    )


def drop_other_data(results: dict[str, Any], data_key: str, log: Callable[[str], None]) -> None:
    """Remove the cells of other data (another simulator or spec) from ``results``: figures
    of different data never mix, not even in the file."""
    for name, by_seed in list(results["cells"].items()):
        stale = [seed for seed, c in by_seed.items() if c["data"] != data_key]
        for seed in stale:
            log(f"[quality] dropping {name} seed {seed}: made on data {by_seed[seed]['data']}")
            del by_seed[seed]
        if not by_seed:
            del results["cells"][name]


def write_results(path: Path, results: dict[str, Any], data_key: str) -> None:
    """Recompute the per-variant summaries of the current data's cells and write atomically."""
    current = {
        name: {seed: c["metrics"] for seed, c in by_seed.items() if c["data"] == data_key}
        for name, by_seed in results["cells"].items()
    }
    results["variants"] = {name: summarise(c) for name, c in current.items() if c}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(results, indent=1) + "\n")
    tmp.replace(path)


# --- the targets of the issue and the doc -----------------------------------------------------


def targets(variants: dict[str, Any]) -> dict[str, Any]:
    """The must-show checks of issue 11 on the means (golfer against constant_velocity)."""
    if "golfer" not in variants or "constant_velocity" not in variants:
        return {}
    g, c = variants["golfer"]["mean"], variants["constant_velocity"]["mean"]
    out: dict[str, Any] = {
        "min_ade_ratio": g["min_ade"] / c["min_ade"],
        "soft_map_ratio": g["soft_map"] / c["soft_map"] if c["soft_map"] > 0 else math.inf,
    }
    out["min_ade_ratio_at_most_0.45"] = out["min_ade_ratio"] <= 0.45
    out["soft_map_ratio_at_least_1.3"] = out["soft_map_ratio"] >= 1.3
    worse = []
    for group in ("by_type", "by_time"):
        for key, gm in g[group].items():
            cm = c[group][key]
            if gm["min_ade"] >= cm["min_ade"]:
                worse.append(f"{key} min_ade")
            if gm["soft_map"] <= cm["soft_map"]:
                worse.append(f"{key} soft_map")
    out["worse_than_baseline"] = worse
    out["loss_spikes"] = sum(int(x["loss_spikes"]) for x in variants["golfer"]["per_seed"])
    out["loss_spikes_abs_median"] = sum(
        int(x.get("loss_spikes_abs_median", 0)) for x in variants["golfer"]["per_seed"]
    )
    out["max_train_wall_s"] = max(x["train_wall_s"] for x in variants["golfer"]["per_seed"])
    out["min_train_wall_s"] = min(x["train_wall_s"] for x in variants["golfer"]["per_seed"])
    out["max_train_cpu_s"] = max(
        x.get("train_cpu_s", math.nan) for x in variants["golfer"]["per_seed"]
    )
    return out


def _pm(mean: float, std: float, digits: int = 3) -> str:
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def _pm_cells(variant: dict[str, Any], keys: tuple[str, ...]) -> str:
    """The ``mean ± std`` table cells of ``variant``'s metrics ``keys``, joined by `` | ``."""
    return " | ".join(_pm(variant["mean"][k], variant["std"][k]) for k in keys)


def exploration_lines(path: Path, baselines: dict[str, dict[str, Any]] | None = None) -> list[str]:
    """The doc's section on the exploration cells of ``bench/quality_explore.py`` (one table per
    data set; ratios against that data's constant-velocity row, or against ``baselines[key]``,
    the baseline's metrics on data ``key`` from the results file)."""
    if not path.is_file():
        return []
    rows = [json.loads(x) for x in path.read_text().splitlines() if x.strip()]
    lines = [
        "",
        "## Exploration cells",
        "",
        "Single-seed, short cells of `bench/quality_explore.py` (the `demo` experiment of their "
        "commit with the overrides shown; at the commits before the recipe landed the `demo` "
        "preset was the earlier recipe: Gaussian, current-velocity anchor, every sample). "
        "They chose the recipe; they are no measurement of it: one seed each, and the earlier "
        "ones on a small data set at a third of the budget (those on the benchmark's own data "
        "train for its full budget; there the ratios are against the baseline's row above).",
    ]
    for key in dict.fromkeys(r["data"] for r in rows):
        group = [r for r in rows if r["data"] == key]
        cv = next((r for r in group if r["name"] == "cv"), None) or (baselines or {}).get(key)
        spec = group[0]["data_spec"]
        which = (
            "the benchmark's simulator"
            if group[0]["simulator"] == simulator_fingerprint()
            else "an earlier simulator than the benchmark's"
        )
        lines += [
            "",
            f"Data {key} (simulator fingerprint {group[0]['simulator']}, {which}; "
            f"{spec['train_scenarios']} training / {spec['val_scenarios']} validation scenarios, "
            f"seed {spec['seed']}):",
            "",
            "| cell | commit | steps | overrides | soft mAP | minADE (m) | minADE V / P / C | "
            "soft mAP V / P / C | loss spikes (earlier count) |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in group:
            rel = cv is not None and r is not cv
            sm = f" ({r['soft_map'] / cv['soft_map']:.2f}x)" if rel and cv else ""
            ade = f" ({r['min_ade'] / cv['min_ade']:.2f}x)" if rel and cv else ""
            bt = r["by_type"]
            types = ("VEHICLE", "PEDESTRIAN", "CYCLIST")
            label = r["name"] + (f" (seed {r['seed']})" if r.get("seed") else "")
            lines.append(
                f"| {label} | `{r['commit'][:7]}{'+dirty' if 'dirty' in r['commit'] else ''}`"
                f" | {r['steps'] if r['name'] != 'cv' else '-'} | "
                f"{' '.join(r['overrides']) or ('baseline' if r['name'] == 'cv' else '-')} | "
                f"{r['soft_map']:.4f}{sm} | {r['min_ade']:.3f}{ade} | "
                + " / ".join(f"{bt[t]['min_ade']:.2f}" for t in types)
                + " | "
                + " / ".join(f"{bt[t]['soft_map']:.3f}" for t in types)
                + f" | {r['loss_spikes']} ({r.get('loss_spikes_abs_median', '-')}) |"
            )
    return lines


def average_lines(variants: dict[str, Any]) -> list[str]:
    """The doc's paired comparison of each run's weight average against its optimizer weights
    (variants whose every cell evaluated both; see :func:`run_cell`)."""
    paired = {
        n: v for n, v in variants.items() if all("without_average" in c for c in v["per_seed"])
    }
    if not paired:
        return []
    lines = [
        "",
        "## The weight average against the optimizer's own weights (the same runs)",
        "",
        "Each run evaluated twice: its exponential moving average of the weights "
        "(`train.ema_decay`, what it predicts with) and the weights the optimizer ended on. "
        "Same seed, data order and steps, so the difference is paired: mean ± standard "
        "deviation of the per-seed differences (average minus optimizer weights).",
        "",
        "| variant | seeds | soft mAP average | soft mAP optimizer | difference | "
        "minADE average (m) | minADE optimizer (m) | difference |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, v in paired.items():
        cells = [(c, c["without_average"]) for c in v["per_seed"]]
        row = [f"| {name} | {len(cells)} "]
        for key in ("soft_map", "min_ade"):
            avg = [a[key] for a, _ in cells]
            raw = [r[key] for _, r in cells]
            diff = [a - r for a, r in zip(avg, raw)]
            row.append(
                f"| {_pm(_mean(avg), _std(avg))} | {_pm(_mean(raw), _std(raw))} | "
                f"{_mean(diff):+.3f} ± {_std(diff):.3f} "
            )
        lines.append("".join(row) + "|")
    return lines


def _cell_commits(results: dict[str, Any], name: str) -> str:
    """The short commits a variant's cells ran at, for a table cell ("-" when none)."""
    cells = results.get("cells", {}).get(name, {}).values()
    return ", ".join(sorted({f"`{c['commit'][:7]}`" for c in cells})) or "-"


def earlier_rows_lines(variants: dict[str, Any], path: Path = EARLIER_RESULTS) -> list[str]:
    """The rows of an earlier data's results file that the current results lack."""
    if not path.exists():
        return []
    earlier = json.loads(path.read_text())
    rows = {n: v for n, v in earlier["variants"].items() if n not in variants}
    if not rows:
        return []
    shown = path.relative_to(REPO) if path.is_relative_to(REPO) else path
    lines = [
        "",
        "## Rows measured on the earlier data",
        "",
        f"Not rerun on the current data; from `{shown}` (data: "
        f"{earlier['meta']['data_description'].rstrip('.')}). The recipe below was chosen with them; "
        "`golfer` and `constant_velocity` of the same data are there too, as the scale to "
        "read them by.",
        "",
        "| variant | seeds | commit | soft mAP | minADE (m) | minFDE (m) | miss rate |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, v in earlier["variants"].items():
        if name not in rows and name not in ("golfer", "constant_velocity"):
            continue
        metrics = _pm_cells(v, ("soft_map", "min_ade", "min_fde", "miss_rate"))
        lines.append(f"| {name} | {len(v['seeds'])} | {_cell_commits(earlier, name)} | {metrics} |")
    return lines


def render_doc(results: dict[str, Any]) -> str:
    variants = results["variants"]
    stamp = results["meta"]
    lines = [
        "# Learning quality",
        "",
        "Written by `bench/quality.py` from `bench/results/quality.json`; do not edit by hand.",
        "",
        f"Last run: commit `{stamp['commit']}`, {stamp['date']}, `{stamp['command']}` (each "
        "variant's cells name their own commit below; the results file has each cell's command "
        "and date).",
        f"Machine: {stamp['machine']} (shared with other work: the load average at the start and "
        "end of each cell is in the results file).",
        "",
        f"Data: {stamp['data_description']}",
        "",
        "Figures are means ± sample standard deviation over the seeds (training seeds; the data "
        "is fixed).",
        "",
        "## Variants",
        "",
        "| variant | seeds | commit | soft mAP | mAP | minADE (m) | minFDE (m) | miss rate | "
        "overlap | train s | samples/s | loss spikes |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, v in variants.items():
        m = v["mean"]
        metrics = _pm_cells(
            v, ("soft_map", "map", "min_ade", "min_fde", "miss_rate", "overlap_rate")
        )
        lines.append(
            f"| {name} | {len(v['seeds'])} | {_cell_commits(results, name)} | {metrics} | "
            f"{m['train_wall_s']:.0f} | {m['train_samples_per_s']:.0f} | "
            f"{sum(int(x['loss_spikes']) for x in v['per_seed'])} |"
        )
    derived = [
        f"- `{name}` seed {seed}: {c['derived_from']}"
        for name in variants
        for seed, c in sorted(results.get("cells", {}).get(name, {}).items())
        if c.get("derived_from")
    ]
    if derived:
        lines += ["", "Cells evaluated from another row's runs:", "", *derived]
    lines += average_lines(variants)
    lines += earlier_rows_lines(variants)
    if "golfer" in variants:
        g = variants["golfer"]
        per = g["per_seed"]
        golfer_cells = results.get("cells", {}).get("golfer", {})
        steps = per[0].get("train_steps", 0)
        lines += [
            "",
            "## Budget",
            "",
            f"`golfer` trains {steps} steps of {per[0].get('train_samples', 0) // max(steps, 1)} "
            f"samples ({per[0].get('train_samples', 0):,} samples) per seed on "
            f"{per[0].get('train_cpu_threads', 1)} intra-op thread(s) (`train.cpu_threads`), with "
            "batches built in the training process (`train.num_workers: 0`). Wall time per "
            "seed: "
            + ", ".join(f"{x['train_wall_s']:.0f}" for x in per)
            + " s, at load averages (1 min, start and end of each cell) "
            + ", ".join(f"{x['load_average_1m'][0]:.1f}/{x['load_average_1m'][1]:.1f}" for x in per)
            + "; the host's CPU steal over the training (a shared virtual machine: the time "
            "its CPUs were taken by other guests) "
            + ", ".join(f"{100 * x.get('train_steal_fraction', math.nan):.1f}%" for x in per)
            + "; the training process used "
            + ", ".join(f"{x.get('train_cpu_s', math.nan):.0f}" for x in per)
            + " CPU seconds (all its threads); the cells ran on "
            + ", ".join(str(golfer_cells.get(str(x), {}).get("date", "?")) for x in g["seeds"])
            + ". The "
            "budget is 10 minutes for a lone run on the 2-core machine; cells run two at a "
            "time (`--jobs 2`) share the cores with each other's workers and take longer.",
        ]
    lines += [
        "",
        "## The recipe",
        "",
        "`configs/demo.yaml` (the `demo` preset; `golfer demo` trains it for fewer steps):",
        "",
        "- masked goal conditioning read per sample (`model.goal_mask_unit: sample`, now the "
        "default): 85% of the training samples are the fully masked prediction task, the others "
        "show one future state. The per-state reading shows a state in practically every sample "
        "(0.85^72 is about 1e-5), a case inference never sees (the `goal_per_state` row, where "
        "measured, is that reading at the same budget);",
        "- the means are offsets from the target's constant-velocity extrapolation "
        "(`model.trajectory_anchor: constant_velocity`): a fresh network predicts the baseline; "
        "the anchor moves at the mean of the target's velocities over its last 5 history steps "
        "(`model.anchor_velocity_steps: 5`), so the perception noise on the current velocity "
        "does not steer every mode;",
        "- a Laplace likelihood (`model.likelihood: laplace`): the NLL grows linearly with the "
        "error instead of quadratically, so one sample far from every mode cannot dominate a "
        "batch when the scales have shrunk late in training, and the means fit an L1 loss, "
        "closer to minADE;",
        "- 80% of the stationary training samples left out (`train.stationary_keep_fraction: "
        "0.2`; targets whose future ends within 0.5 m of where they are): in an `--all-agents` "
        "cache of SUMO data about two thirds of the vehicle samples are parked or waiting "
        "cars, while the evaluated targets are chosen among moving agents;",
        "- the decoder branches 64 wide (the `small` preset's) and the cache's mix of object "
        "types (`train.type_balance: 0`): branches 256 wide with vehicles, pedestrians and "
        "cyclists in equal shares of every epoch, chosen on single-seed cells on 2026-12-18, "
        "were behind on both means over 3 seeds (the `wide_decoder_type_balance` row, against "
        "`previous_recipe`), though ahead on cyclists;",
        "- 6000 steps on both cores (`train.max_steps: 6000`, `train.cpu_threads: 2`) and "
        "AdamW's fused kernel: `bench/train_speed.py --quick` measured 85 ms a step on two "
        "threads against 113 on one (2026-12-20); 4000 steps took 273-289 s a seed on that "
        "day's machine (the `steps_4000_two_threads` row), so 6000 fit the 10 minutes with "
        "room for a slower host (earlier machines of this project ran 2-3x slower a step). "
        "The room was not enough on the slow machine of 2026-12-23 (the earlier data): the "
        "same `--quick` run measured 156 ms a step (1.8x), with the host's steal under 2%, "
        "and that data's `golfer` seeds 3 and 4 took 724 and 859 s, over the 10 minutes; "
        "the CPU seconds of the same 6000 steps (833-973 s on 2026-12-20, 1375-1633 s then) "
        "say the cores themselves were slower. The budget is met on a machine as fast as that "
        "of 2026-12-20, not on every 2-core machine. "
        "Each doubling of the steps helped on the earlier data: 2000 steps gave soft mAP 0.258 "
        "and minADE 1.66 m (the `ema_0998` row's paired table, in docs/quality.md at commit "
        "ea0efc6), 4000 steps 0.267 and 1.56 m;",
        "- no mirror augmentation (`train.mirror_prob: 0`): mirroring half the training "
        "samples across the agent frame's x axis was behind on both means at 4000 steps "
        "(`steps_4000_mirror` against `steps_4000`: soft mAP 0.259 against 0.271, minADE "
        "1.58 against 1.53 m), probably because SUMO drives on the right, so a mirrored "
        "scene is one the validation data never shows;",
        "- batches built in the training process (`train.num_workers: 0`, since 2026-12-18 "
        "evening): on 2 cores a loader process takes CPU from the two compute threads, and "
        "`bench/train_speed.py --quick` measured 1.09x the samples/s without it, with the same "
        "batches and so the same training (the same final loss);",
        "- no weight average (`train.ema_decay: 0`): with decay 0.998 the average was level "
        "with the optimizer's own weights on soft mAP and behind on minADE (the paired table "
        "above: cosine decay to 1% of the peak rate leaves little noise to average, and the "
        "average lags the last steps' progress); the option stays for longer or constant-rate "
        "schedules;",
        "- the scales start at 2 m (`model.initial_scale_m`) and positions and velocities enter "
        "the network divided by 20 m and 10 m/s: the first steps' NLL is a few nats instead of "
        "hundreds;",
        "- 10 road points per polyline at stride 4 (the same 40 m of road as 20 at stride 2): "
        "about 1.5x the training samples/s;",
        "- the `small` encoder (32 wide), AdamW at 3e-3 with 50 warm-up steps and a cosine decay, "
        "batch 32, gradients clipped at norm 1.",
        "",
        "These were chosen with single-seed cells of `bench/quality_explore.py` (listed at the "
        "end: the earlier ones on a small data set, the last ones on this benchmark's data at "
        "its budget); the tables above are what the choice gives. One seed is a weak guide: "
        "the seeds of one recipe differ by up to a third of a metre in minADE here (the "
        "`steps_4000_two_threads` row: 1.39 to 1.72 m), and the same seed ends elsewhere on "
        "one thread than on two (`steps_4000` against `steps_4000_two_threads`).",
        "",
        "Loss spikes: steps after warm-up whose loss, measured from its lower bound (the NLL "
        "of an exact mean at the smallest scale, `golfer.model.nll_floor`; the cross-entropy "
        "is >= 0), exceeds 5x the median of the same over the previous 100 steps. The issue "
        "asks that no step exceed 5x the running median; an NLL is defined only up to "
        "additive constants and can be negative, where 5x its median is no threshold, so the "
        "ratio is taken on the loss above its floor. The earlier count (`loss - median > "
        "4 |median|`, which flags ordinary noise once the median nears 0) is in the results "
        "as `loss_spikes_abs_median` and in the targets below.",
    ]
    lines += ["", "Descriptions:", ""]
    lines += [f"- `{n}`: {VARIANTS[n].description}" for n in variants if n in VARIANTS]
    if "golfer" in variants and "constant_velocity" in variants:
        g, c = variants["golfer"], variants["constant_velocity"]
        lines += [
            "",
            "## golfer against constant velocity, per object type and horizon",
            "",
            "| group | golfer minADE | baseline minADE | golfer soft mAP | baseline soft mAP |",
            "|---|---|---|---|---|",
        ]
        for group in ("by_type", "by_time"):
            for key in g["mean"][group]:
                gm, gs = g["mean"][group][key], g["std"][group][key]
                cm = c["mean"][group][key]
                lines.append(
                    f"| {key} | {_pm(gm['min_ade'], gs['min_ade'])} | {cm['min_ade']:.3f} | "
                    f"{_pm(gm['soft_map'], gs['soft_map'])} | {cm['soft_map']:.3f} |"
                )
        t = results.get("targets", {})
        if t:
            lines += [
                "",
                "## Targets of issue 11",
                "",
                f"- minADE ratio golfer / baseline: {t['min_ade_ratio']:.3f} (target <= 0.45, "
                f"goal 0.35): {'met' if t['min_ade_ratio_at_most_0.45'] else 'not met'}",
                f"- soft mAP ratio: {t['soft_map_ratio']:.2f} (target >= 1.3, goal 2): "
                f"{'met' if t['soft_map_ratio_at_least_1.3'] else 'not met'}",
                "- golfer better than the baseline in every type and horizon: "
                + (
                    "yes"
                    if not t["worse_than_baseline"]
                    else "no: " + ", ".join(t["worse_than_baseline"])
                ),
                "- loss spikes after warm-up (over all golfer seeds; loss above its lower "
                f"bound over 5x the running median of the same): {t['loss_spikes']} (the earlier "
                "count, `loss - median > 4 |median|`: "
                f"{t.get('loss_spikes_abs_median', 'not measured')})",
                f"- golfer training wall time: longest {t['max_train_wall_s']:.0f} s, shortest "
                f"{t.get('min_train_wall_s', math.nan):.0f} s (the budget: 600 s for a lone run "
                "on the 2-core machine; cells side by side take longer)",
            ]
    baseline = variants.get("constant_velocity")
    lines += exploration_lines(
        EXPLORE_RESULTS, {stamp["data"]: baseline["mean"]} if baseline else None
    )
    return "\n".join(lines) + "\n"


# --- main -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _CellRun:
    """What every cell of one invocation shares."""

    root: Path
    workers: int
    temp: Path
    max_steps: int | None
    results_path: Path
    data_key: str


def _cell_by_name(
    name: str, seed: int, run: _CellRun, variants: dict[str, Variant] | None = None
) -> dict[str, Any]:
    """:func:`run_cell` of the variant ``name`` of ``variants`` (default :data:`VARIANTS`; a
    process-pool task: variants do not pickle)."""
    return run_cell(
        (VARIANTS if variants is None else variants)[name],
        seed,
        run.root,
        run.workers,
        run.temp / f"{name}-{seed}",
        max_steps=run.max_steps,
        keep_checkpoint=cell_checkpoint(run.root, run.results_path.stem, name, seed),
    )


def _store_cell(
    name: str, seed: int, metrics: dict[str, Any], run: _CellRun, results: dict[str, Any]
) -> None:
    results["cells"].setdefault(name, {})[str(seed)] = {
        "data": run.data_key,
        "commit": results["meta"]["commit"],
        "command": results["meta"]["command"],
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "metrics": metrics,
    }
    write_results(run.results_path, results, run.data_key)


def run_cells(
    todo: list[tuple[str, int]],
    run: _CellRun,
    results: dict[str, Any],
    jobs: int,
    log: Callable[[str], None],
    *,
    variants: dict[str, Variant] | None = None,
    cell: Callable[[str, int, _CellRun], dict[str, Any]] = _cell_by_name,
    after_cell: Callable[[], None] | None = None,
) -> None:
    """Run the (variant, seed) cells of ``todo``, ``jobs`` at a time (each a process training on
    its variant's ``train.cpu_threads``), writing the results file as each cell ends.

    ``variants`` (default :data:`VARIANTS`) and ``cell`` (a module-level function of a name, a
    seed and ``run``, so that worker processes can import it) let other benchmarks run their own
    rows; ``after_cell`` runs after each stored cell (e.g. to rewrite a doc).
    """
    import concurrent.futures
    import multiprocessing

    variants = VARIANTS if variants is None else variants
    # Caches first, once per feature config: parallel cells must not build the same one.
    for name in dict.fromkeys(n for n, _ in todo):
        experiment = variants[name].experiment
        if experiment is not None:
            prepare_cache(run.root, experiment().features, run.workers)
    for name, seed in todo:
        log(f"[quality] {name} seed {seed} ...")
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max(jobs, 1), mp_context=context) as pool:
        futures = {pool.submit(cell, n, s, run): (n, s) for n, s in todo}
        for future in concurrent.futures.as_completed(futures):
            name, seed = futures[future]
            metrics = future.result()
            _store_cell(name, seed, metrics, run, results)
            log(
                f"[quality] {name} seed {seed}: soft mAP {metrics['soft_map']:.4f}, minADE "
                f"{metrics['min_ade']:.3f} m, {metrics['train_wall_s']:.0f} s, "
                f"{metrics['loss_spikes']} spikes"
            )
            if after_cell is not None:
                after_cell()


def _parse_list(text: str | None) -> list[str] | None:
    return None if text is None else [x for x in text.split(",") if x]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="tiny data and budget, temp files")
    parser.add_argument("--variants", help=f"comma-separated (known: {', '.join(VARIANTS)})")
    parser.add_argument("--seeds", help="comma-separated training seeds (default: 0,1,2)")
    parser.add_argument("--workers", type=int, default=2, help="simulation/preprocess processes")
    parser.add_argument("--results", type=Path, default=None, help="results file")
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="cells trained at once, each a process on its variant's train.cpu_threads "
        "(default 1; the golfer recipe uses both cores of the benchmark machine)",
    )
    parser.add_argument(
        "--render", action="store_true", help="only rewrite docs/quality.md from the results file"
    )
    args = parser.parse_args(argv)
    if args.render:
        results = load_results(args.results or RESULTS)
        results["targets"] = targets(results["variants"])
        DOC.write_text(render_doc(results))
        print(json.dumps({"targets": results.get("targets", {}), "doc": str(DOC)}))
        return 0

    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    names = _parse_list(args.variants)
    seeds = [int(s) for s in _parse_list(args.seeds) or []] or list(DEFAULT_SEEDS)
    explicit = names is not None or args.seeds is not None
    if names is None:
        names = ["constant_velocity", "golfer"] if args.quick else list(VARIANTS)
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        parser.error(f"unknown variant {unknown[0]!r} (known: {', '.join(VARIANTS)})")
    temp = Path(tempfile.mkdtemp(prefix="golfer-quality-"))
    try:
        if args.quick:
            root, spec = DATA_DIR / "quick", QUICK_DATA
            results_path = args.results or temp / "quality.json"
            seeds = seeds[:1] if not args.seeds else seeds
        else:
            root, spec = DATA_DIR / "full", FULL_DATA
            results_path = args.results or RESULTS
        data_key = prepare_data(root, spec, args.workers, log)
        results = load_results(results_path)
        drop_other_data(results, data_key, log)
        results["meta"] = {  # the stamp: commit, machine, command
            "commit": _git_commit(),
            "machine": machine(),
            "command": shlex.join(["python", "bench/quality.py", *(argv or sys.argv[1:])]),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "data": data_key,
            "data_description": (
                f"{spec.train_scenarios} training scenarios ({spec.train_windows_per_network} "
                f"windows per network, a window every {spec.train_window_stride_steps} steps), "
                f"{spec.val_scenarios} validation scenarios (the simulator's default windows: "
                "non-overlapping, 10 per network), simulator fingerprint "
                f"{simulator_fingerprint()}, seeds {spec.seed}/{spec.seed + 1}."
            ),
        }
        todo = [
            (name, seed)
            for name in names
            for seed in ([0] if VARIANTS[name].experiment is None else seeds)
            if explicit or results["cells"].get(name, {}).get(str(seed), {}).get("data") != data_key
        ]
        run = _CellRun(
            root, args.workers, temp, QUICK_STEPS if args.quick else None, results_path, data_key
        )
        run_cells(todo, run, results, args.jobs, log)
        write_results(results_path, results, data_key)
        results["targets"] = targets(results["variants"])
        write_results(results_path, results, data_key)
        if not args.quick and args.results is None:
            DOC.write_text(render_doc(results))
    finally:
        shutil.rmtree(temp, ignore_errors=True)
    print(
        json.dumps(
            {
                "variants": {
                    n: {k: v["mean"][k] for k in (*METRIC_KEYS, "train_wall_s", "loss_spikes")}
                    for n, v in results["variants"].items()
                },
                "targets": results["targets"],
                "results": str(results_path),
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
