"""The paper's claims, measured: ablations of MnM, goal conditioning, heads, Match and the ensemble.

Every row is a variant of the CPU recipe (``experiment_preset("demo")``) trained on the quality
benchmark's data (``bench/quality.py``: same simulated scenarios, same seeds) for the shared
budget :data:`ABLATION_STEPS` on one thread (two cells side by side on the 2-core machine); the
``golfer`` row is the default at that same budget, so that every row compares against a model
trained exactly as long. Each row is compared with ``golfer`` by the difference of the seed
means against two standard errors of that difference (``sqrt(s1^2/n1 + s2^2/n2)``).

The ensemble rows train nothing: the ``golfer`` row's seeds 0, 1, 2 are combined by the paper's
weighted k-means into 6 modes (:func:`golfer.predict.ensemble_predictions`) and, as the naive
alternative, by the 6 best scores of the pooled 18 modes (:func:`golfer.predict.pooled_top_k`).
The cost columns (parameters, floating-point operations and autograd's saved tensors of one
training step of 32 samples at the recipe's input size) come from ``bench/model_speed.py``'s
runner; samples/s are the cells' own.

    python bench/ablations.py [--quick] [--rows golfer,attention] [--seeds 0,1,2] [--jobs 2]
    python bench/ablations.py --render          # rewrite docs/ablations.md from the results

Results go to ``bench/results/ablations.json`` (the shape of ``bench/results/quality.json``:
``{"variants": {NAME: {"seeds", "mean", "std", "per_seed"}}, "cells": ..., "ensemble": ...}``)
as each cell ends, and ``docs/ablations.md`` (tables and ``docs/images/ablations_cost.png``) is
rewritten after each; a rerun keeps the cells already there and runs the missing ones, so the
table, hours of 2-core training, grows over several invocations. ``--quick`` (about a minute)
runs two rows of two seeds on a tiny data set into a temporary folder. The last line of stdout is one JSON
object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shlex
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
# The random batches of the cost columns live beside the tests, not in src/.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import quality

ABLATION_STEPS = 900
"""The shared budget of every row: half of the 1,800 single-thread steps of the earlier recipe."""
RESULTS = quality.REPO / "bench" / "results" / "ablations.json"
DOC = quality.REPO / "docs" / "ablations.md"
PLOT = quality.REPO / "docs" / "images" / "ablations_cost.png"
COST_BATCH = 32


@dataclass(frozen=True)
class Row:
    """One ablation: a variant and the claim it tests.

    Attributes:
        variant: the experiment (``quality.Variant``; its name is the row's key).
        claim: key of :data:`CLAIMS` the row belongs to.
        derived: its budget derives from other rows' cells (run after them).
    """

    variant: quality.Variant
    claim: str
    derived: bool = False

    @property
    def name(self) -> str:
        return self.variant.name


def ablation(train: dict[str, Any] | None = None, **model: Any) -> Callable[[], Any]:
    """The recipe at :data:`ABLATION_STEPS` on one thread, with ``model`` / ``train`` overrides."""
    return quality.recipe({"max_steps": ABLATION_STEPS, "cpu_threads": 1, **(train or {})}, **model)


_ATTENTION = {"mix": "attention", "extractor_match": "matmul", "interaction_match": "matmul"}
# 34 wide instead of 32: attention has no per-head query maps, and at 32 it has 5.2% fewer
# parameters than the recipe; at 34 it is within 2% (the rows' parameter counts are in the doc).
_ATTENTION_EQUAL_PARAMS = {**_ATTENTION, "hidden_dim": 34}


def _equal_time_attention() -> Any:
    """Attention at equal parameters, for the steps that take it the ``golfer`` row's time."""
    results = quality.load_results(RESULTS)
    rates = {}
    for name in ("golfer", "attention"):
        cells = results["cells"].get(name, {}).values()
        values = [c["metrics"]["train_samples_per_s"] for c in cells]
        if not values:
            raise RuntimeError(f"attention_equal_time needs the {name!r} row's cells first")
        rates[name] = sum(values) / len(values)
    steps = round(ABLATION_STEPS * rates["attention"] / rates["golfer"])
    return ablation({"max_steps": steps}, **_ATTENTION_EQUAL_PARAMS)()


CLAIMS = {
    "mnm": (
        "MnM against attention",
        'MnM blocks are "no less expressive" than self-attention at a lower cost.',
    ),
    "goal": (
        "Masked goal conditioning",
        'Masked goal conditioning "helps the network to capture the nonlinear mappings".',
    ),
    "heads": ("Heads", "Multi-head MnM blocks perform best."),
    "match": (
        "Match in the ego interaction",
        "The ego interaction matches by element-wise product with f_E.",
    ),
    "raw_match": (
        "Raw-token Match",
        "The equations match the raw tokens: S = Match(C, X) + X (our default normalises first).",
    ),
    "ensemble": ("Ensemble", "The weighted k-means ensemble improves on a single model."),
}

ROWS: dict[str, Row] = {}


def _row(name: str, claim: str, description: str, build: Callable[[], Any], **kw: Any) -> None:
    ROWS[name] = Row(quality.Variant(name, description, build), claim, **kw)


# In the order they run: one row per claim first, so that a partial table has each verdict.
_row("golfer", "mnm", "the default (MnM, max-pool Mix) at the ablation budget", ablation())
_row(
    "attention",
    "mnm",
    "Mix = attention everywhere, 34 wide (parameters within 2% of the default)",
    ablation(**_ATTENTION_EQUAL_PARAMS),
)
_row("goal_off", "goal", "no goal conditioning", ablation(goal_enabled=False))
_row("heads_1", "heads", "1 head (the default has 2)", ablation(num_heads=1))
_row("heads_4", "heads", "4 heads", ablation(num_heads=4))
_row(
    "goal_per_state",
    "goal",
    "the per-state reading: 85% of the future states masked, then at most one kept",
    ablation(goal_mask_unit="state"),
)
_row(
    "attention_extractors",
    "mnm",
    "attention in the feature extractors only (the interaction keeps max-pool and product)",
    ablation(mix="attention", extractor_match="matmul", interaction_mix="max"),
)
_row(
    "attention_interaction",
    "mnm",
    "attention in the ego interaction only (the extractors keep max-pool and concat)",
    ablation(interaction_mix="attention", interaction_match="matmul"),
)
_row(
    "interaction_concat",
    "match",
    "Match = concat in the ego interaction (the default: element-wise product)",
    ablation(interaction_match="concat"),
)
_row(
    "raw_token_match",
    "raw_match",
    "the paper's raw-token Match (`model.match_normalized: false`)",
    ablation(match_normalized=False),
)
_row(
    "goal_ratio_050",
    "goal",
    "the per-sample reading with half the samples masked (`goal_mask_ratio: 0.5`)",
    ablation(goal_mask_ratio=0.5),
)
_row(
    "goal_ratio_095",
    "goal",
    "the per-sample reading with 95% of the samples masked",
    ablation(goal_mask_ratio=0.95),
)
_row(
    "goal_agents_only",
    "goal",
    "the goal always joins the agent set (`goal_join_agents_prob: 1`)",
    ablation(goal_join_agents_prob=1.0),
)
_row(
    "goal_roads_only",
    "goal",
    "the goal always joins the road set (`goal_join_agents_prob: 0`)",
    ablation(goal_join_agents_prob=0.0),
)
_row(
    "attention_equal_time",
    "mnm",
    "attention as in `attention`, trained for the steps that take it the default's wall time",
    _equal_time_attention,
    derived=True,
)
VARIANTS = {name: row.variant for name, row in ROWS.items()}
QUICK_ROWS = ("golfer", "attention")
QUICK_SEEDS = (0, 1)


def ablation_cell(name: str, seed: int, run: Any) -> dict[str, Any]:
    """The cell of the row ``name`` (a process-pool task: it must be importable by name)."""
    return quality._cell_by_name(name, seed, run, VARIANTS)


# --- cost and the ensemble -------------------------------------------------------------------


def step_cost(config: Any) -> dict[str, float]:
    """Parameters, FLOPs and saved-tensor bytes of one training step of :data:`COST_BATCH`
    full samples at ``config``'s input size (``bench/model_speed.py``'s runner, on CPU)."""
    import torch
    from golfer_testing.synthetic import random_batch
    from model_speed import Runner

    from golfer.model import count_parameters

    f = config.features
    batch = random_batch(
        COST_BATCH,
        f.max_agents,
        f.max_polylines,
        f.points_per_polyline,
        full=True,
        generator=torch.Generator().manual_seed(0),
    )
    model = dataclasses.replace(config.model, goal_enabled=False)
    runner = Runner(model, batch, torch.device("cpu"), train=True)
    flops = runner.flops()
    runner.step()
    return {
        "parameters": float(count_parameters(runner.model)),
        "train_gflops_per_step": flops / 1e9,
        "saved_tensors_mb_per_step": runner.peak_bytes / 2**20,
    }


def ensemble_rows(root: Path, benchmark: str, seeds: list[int]) -> dict[str, Any] | None:
    """Weighted k-means and pooled top 6 of the ``golfer`` row's seeds (``None``: not all kept)."""
    from golfer.experiment import load_checkpoint
    from golfer.predict import ensemble_predictions, pooled_top_k, predict_checkpoints

    paths = [quality.cell_checkpoint(root, benchmark, "golfer", s) for s in seeds]
    if not all(p.is_file() for p in paths):
        return None
    val = str(root / "val" / "*")
    parts = [predict_checkpoints([load_checkpoint(p)], val).predictions for p in paths]
    return {
        "seeds": seeds,
        "singles": [quality.evaluate_cell(p, val) for p in parts],
        "kmeans": quality.evaluate_cell(ensemble_predictions(parts), val),
        "top6": quality.evaluate_cell(pooled_top_k(parts), val),
    }


# --- comparisons ------------------------------------------------------------------------------

TESTED = (("soft_map", True), ("min_ade", False))
"""The metrics of the verdicts, with whether higher is better."""


def compare(row: dict[str, Any], ref: dict[str, Any], key: str, higher: bool) -> dict[str, Any]:
    """``row`` against ``ref`` on ``key``: the difference of the means, two standard errors of
    it, and whether it is beyond them (``None`` with fewer than 2 seeds on either side)."""
    n1, n2 = len(row["seeds"]), len(ref["seeds"])
    diff = row["mean"][key] - ref["mean"][key]
    se = math.sqrt(row["std"][key] ** 2 / max(n1, 1) + ref["std"][key] ** 2 / max(n2, 1))
    beyond = None if min(n1, n2) < 2 else abs(diff) > 2 * se
    return {"diff": diff, "two_se": 2 * se, "beyond": beyond, "better": (diff > 0) == higher}


def _ahead(row: dict[str, Any], ref: dict[str, Any]) -> bool | None:
    """Ahead of ``ref`` beyond 2 SE on a tested metric and not behind beyond it on the other."""
    tests = [compare(row, ref, key, higher) for key, higher in TESTED]
    if any(t["beyond"] is None for t in tests):
        return None
    ahead = any(t["beyond"] and t["better"] for t in tests)
    behind = any(t["beyond"] and not t["better"] for t in tests)
    return ahead and not behind


def verdict_against(rows: list[str], ref: str, variants: dict[str, Any]) -> str:
    """``ref``'s claim against ``rows``: confirmed (ahead of every row), refuted (a row is
    ahead of it), not distinguishable, or not measured yet."""
    present = [r for r in rows if r in variants]
    if ref not in variants or not present:
        return "not measured yet"
    ref_ahead = [_ahead(variants[ref], variants[r]) for r in present]
    row_ahead = [_ahead(variants[r], variants[ref]) for r in present]
    if None in ref_ahead or None in row_ahead:
        return "not measured yet (fewer than 2 seeds)"
    if any(row_ahead):
        return "refuted"
    if all(ref_ahead) and len(present) == len(rows):
        return "confirmed"
    return "not distinguishable"


def ensemble_tests(ensemble: dict[str, Any]) -> dict[str, tuple[float, float]]:
    """Per tested metric: the k-means ensemble minus the single models' mean, and two standard
    errors of that mean."""
    singles = ensemble["singles"]
    n = len(singles)
    out = {}
    for key, _ in TESTED:
        values = [x[key] for x in singles]
        mean = sum(values) / n
        std = math.sqrt(sum((x - mean) ** 2 for x in values) / (n - 1)) if n > 1 else 0.0
        out[key] = (ensemble["kmeans"][key] - mean, 2 * std / math.sqrt(n))
    return out


def ensemble_verdict(ensemble: dict[str, Any] | None) -> str:
    if not ensemble:
        return "not measured yet"
    better = worse = False
    tests = ensemble_tests(ensemble)
    for key, higher in TESTED:
        diff, two_se = tests[key]
        if abs(diff) > two_se:
            better |= (diff > 0) == higher
            worse |= (diff > 0) != higher
    if better and not worse:
        return "confirmed"
    if worse and not better:
        return "refuted"
    return "not distinguishable"


def verdicts(results: dict[str, Any]) -> dict[str, str]:
    v = results.get("variants", {})
    return {
        "mnm": mnm_verdict(v),
        "goal": verdict_against(["goal_off"], "golfer", v),
        "heads": _heads_verdict(v),
        "ensemble": ensemble_verdict(results.get("ensemble")),
        "match": verdict_against(["interaction_concat"], "golfer", v),
        "raw_match": verdict_against(["golfer"], "raw_token_match", v),
    }


MNM_RULE = (
    "Verdict rule for this claim, which has two halves (no less expressive at equal size; a "
    "lower cost): refuted when attention is ahead of MnM beyond 2 SE at equal parameters or at "
    "equal training wall time; confirmed when it is ahead at neither and MnM is ahead at equal "
    "wall time (the lower cost turned into quality); else not distinguishable."
)


def mnm_verdict(v: dict[str, Any]) -> str:
    """The MnM claim (see :data:`MNM_RULE`) from the ``attention`` (equal parameters) and
    ``attention_equal_time`` rows against ``golfer``."""
    rows = ("attention", "attention_equal_time")
    if "golfer" not in v or not all(r in v for r in rows):
        return "not measured yet"
    attention_ahead = [_ahead(v[r], v["golfer"]) for r in rows]
    mnm_ahead_in_time = _ahead(v["golfer"], v["attention_equal_time"])
    if None in attention_ahead or mnm_ahead_in_time is None:
        return "not measured yet (fewer than 2 seeds)"
    if any(attention_ahead):
        return "refuted"
    return "confirmed" if mnm_ahead_in_time else "not distinguishable"


def _heads_verdict(v: dict[str, Any]) -> str:
    # The claim: more than one head is best. golfer has 2 heads.
    if "heads_1" not in v or "golfer" not in v:
        return "not measured yet"
    multi = [r for r in ("golfer", "heads_4") if r in v]
    ahead = [_ahead(v[r], v["heads_1"]) for r in multi]
    behind = [_ahead(v["heads_1"], v[r]) for r in multi]
    if None in ahead or None in behind:
        return "not measured yet (fewer than 2 seeds)"
    if all(behind):
        return "refuted"
    if any(ahead) and not any(behind):
        return "confirmed"
    return "not distinguishable"


# --- the doc ----------------------------------------------------------------------------------

HEADS_NOTE = (
    "What a head is here: Mix (a max-pool of a linear projection) pools every channel on its "
    "own, so heads do not change it; in Match the context's query map is block-diagonal, H "
    "blocks of (D/H) x (D/H) (`golfer.model.mnm.PoolMatch.query`), so head h of the context "
    "informs only head h of the tokens and the map has D^2/H parameters. More heads are fewer "
    "parameters and less mixing across channels, not more attention patterns. (The attention "
    "rows' heads are ordinary attention heads.)"
)

DECISIONS: dict[str, str] = {}
"""Why the default stays where a row is ahead of it (row name -> text), for the doc."""


def _fmt_compare(t: dict[str, Any], digits: int = 3) -> str:
    if t["beyond"] is None:
        return f"{t['diff']:+.{digits}f} (n < 2)"
    mark = "**yes**" if t["beyond"] else "no"
    return f"{t['diff']:+.{digits}f} (2 SE {t['two_se']:.{digits}f}: {mark})"


def _row_line(name: str, results: dict[str, Any]) -> str:
    v = results["variants"][name]
    m, s = v["mean"], v["std"]
    ref = results["variants"].get("golfer")
    cost = results.get("cost", {}).get(name, {})
    cells = [
        f"`{name}`",
        str(len(v["seeds"])),
        quality._pm(m["soft_map"], s["soft_map"]),
        quality._pm(m["min_ade"], s["min_ade"]),
        quality._pm(m["min_fde"], s["min_fde"]),
        quality._pm(m["miss_rate"], s["miss_rate"]),
    ]
    for key, higher in TESTED:
        if ref is None or name == "golfer":
            cells.append("-")
        else:
            cells.append(_fmt_compare(compare(v, ref, key, higher)))
    steps = m.get("train_steps", float("nan"))
    cells += [
        f"{cost.get('parameters', float('nan')):,.0f}",
        f"{m['train_samples_per_s']:.0f}",
        f"{steps:.0f}",
        f"{m['train_wall_s']:.0f}",
        f"{cost.get('train_gflops_per_step', float('nan')):.2f}",
        f"{cost.get('saved_tensors_mb_per_step', float('nan')):.0f}",
    ]
    return "| " + " | ".join(cells) + " |"


_HEADER = (
    "| row | seeds | soft mAP | minADE (m) | minFDE (m) | miss rate | soft mAP - golfer "
    "(beyond 2 SE?) | minADE - golfer (beyond 2 SE?) | parameters | samples/s | steps | "
    "train s | GFLOP/step | saved MB/step |\n|" + "---|" * 14
)


def _claim_section(claim: str, results: dict[str, Any], verdict: str | None) -> list[str]:
    title, text = CLAIMS[claim]
    lines = [f"## {title}", "", f"The paper: {text}"]
    if verdict is not None:
        lines += ["", f"**Verdict: {verdict}.**"]
    if claim == "mnm":
        lines += ["", MNM_RULE, *_equal_time_lines(results), *_cost_lines(results)]
        lines += _where_lines(results)
    names = [n for n, r in ROWS.items() if r.claim == claim and n in results["variants"]]
    if claim != "mnm" and "golfer" in results["variants"]:
        names = ["golfer", *names]
    if names:
        lines += ["", _HEADER, *(_row_line(n, results) for n in names)]
    missing = [n for n, r in ROWS.items() if r.claim == claim and n not in results["variants"]]
    if missing:
        lines += ["", "Not run yet: " + ", ".join(f"`{n}`" for n in missing) + "."]
    lines += ["", *(f"- `{n}`: {ROWS[n].variant.description}" for n in names + missing)]
    return [*lines, ""]


def _cost_lines(results: dict[str, Any]) -> list[str]:
    """MnM's cost against attention's at equal parameters (samples/s, FLOPs, saved tensors)."""
    v, cost = results.get("variants", {}), results.get("cost", {})
    if not all(n in v and n in cost for n in ("golfer", "attention")):
        return []
    g, a = cost["golfer"], cost["attention"]
    speed = (
        v["golfer"]["mean"]["train_samples_per_s"] / v["attention"]["mean"]["train_samples_per_s"]
    )
    return [
        "",
        f"Cost: MnM trains {speed:.2f}x the samples/s of attention at equal parameters, with "
        f"{a['train_gflops_per_step'] / g['train_gflops_per_step']:.2f}x fewer FLOPs per step "
        f"and {a['saved_tensors_mb_per_step'] / g['saved_tensors_mb_per_step']:.2f}x less "
        "saved-tensor memory; the quality columns say whether it gives anything up for it.",
    ]


def _equal_time_lines(results: dict[str, Any]) -> list[str]:
    """How far the equal-wall-time comparison is from its two-standard-error line."""
    v = results.get("variants", {})
    if not all(n in v for n in ("golfer", "attention_equal_time")):
        return []
    parts = []
    for key, higher in TESTED:
        t = compare(v["golfer"], v["attention_equal_time"], key, higher)
        parts.append(
            f"{key} {t['diff']:+.3f} against 2 SE {t['two_se']:.3f} "
            f"({abs(t['diff']) / max(t['two_se'], 1e-12):.2f}x the line)"
        )
    return [
        "",
        "At equal wall time, MnM minus attention: " + "; ".join(parts) + ". A ratio near 1 "
        "means a verdict that one more seed could move.",
    ]


def _where_lines(results: dict[str, Any]) -> list[str]:
    """Attention in one part of the network only, against the default, in words."""
    v = results.get("variants", {})
    parts = []
    for name, where in (
        ("attention_extractors", "in the feature extractors only"),
        ("attention_interaction", "in the ego interaction only"),
    ):
        if name not in v or "golfer" not in v:
            continue
        tests = {key: compare(v[name], v["golfer"], key, higher) for key, higher in TESTED}
        if _ahead(v[name], v["golfer"]):
            word = "ahead of MnM beyond 2 SE"
        elif _ahead(v["golfer"], v[name]):
            word = "behind MnM beyond 2 SE"
        else:
            word = "not distinguishable from MnM"
        parts.append(
            f"{where}, attention is {word} (soft mAP {tests['soft_map']['diff']:+.3f}, minADE "
            f"{tests['min_ade']['diff']:+.3f} m)"
        )
    return ["", "Where it matters: " + "; ".join(parts) + "."] if parts else []


def _ensemble_section(results: dict[str, Any], verdict: str) -> list[str]:
    title, text = CLAIMS["ensemble"]
    lines = [f"## {title}", "", f"The paper: {text}", "", f"**Verdict: {verdict}.**", ""]
    e = results.get("ensemble")
    if not e:
        return [
            *lines,
            "Not run yet: it needs the `golfer` row's checkpoints of seeds 0, 1, 2.",
            "",
        ]
    lines += [
        "| predictions | soft mAP | minADE (m) | minFDE (m) | miss rate |",
        "|---|---|---|---|---|",
    ]
    for i, single in enumerate(e["singles"]):
        lines.append(_metrics_line(f"`golfer` seed {e['seeds'][i]} alone", single))
    lines.append(_metrics_line("weighted k-means of the 18 modes into 6 (the paper)", e["kmeans"]))
    lines.append(_metrics_line("the 6 best scores of the pooled 18 modes", e["top6"]))
    tests = ensemble_tests(e)
    lines += [
        "",
        "The k-means ensemble minus the single models' mean: "
        + ", ".join(
            f"{key} {diff:+.3f} (2 SE {two_se:.3f})" for key, (diff, two_se) in tests.items()
        )
        + ".",
    ]
    lines += [
        "",
        "Verdict rule: the k-means ensemble against the mean of the single models, beyond two "
        "standard errors of that mean (n = 3) on soft mAP or minADE and not behind on the other.",
        "",
    ]
    return lines


def _metrics_line(label: str, m: dict[str, Any]) -> str:
    keys = ("soft_map", "min_ade", "min_fde", "miss_rate")
    return f"| {label} | " + " | ".join(f"{m[k]:.3f}" for k in keys) + " |"


def _stale_data_lines(meta: dict[str, Any]) -> list[str]:
    """A warning when the simulator has changed since the cells' data was simulated."""
    now = quality.simulator_fingerprint()
    if now in meta.get("data_description", now):
        return []
    return [
        "",
        f"**Earlier data.** The simulator has changed since (fingerprint {now} now; "
        "docs/data.md): these cells measure the earlier data, not the benchmark's current one; "
        "`python bench/ablations.py` reruns them on it.",
    ]


def render_doc(results: dict[str, Any]) -> str:
    meta = results.get("meta", {})
    found = verdicts(results)
    lines = [
        "# The paper's claims, measured",
        "",
        "Written by `bench/ablations.py` from `bench/results/ablations.json`; do not edit by hand.",
        "",
        f"Last run: commit `{meta.get('commit', '?')}`, {meta.get('date', '?')}, "
        f"`{meta.get('command', '?')}`; each cell's commit is in the results file.",
        f"Machine: {meta.get('machine', '?')}.",
        "",
        f"Data: the quality benchmark's ({meta.get('data_description', '?')}). Every row trains "
        f"{ABLATION_STEPS} steps of 32 samples on one thread (two cells side by side), unless "
        "its steps say otherwise; `golfer` is the default recipe at that budget (the quality "
        "benchmark's own `golfer` row trains longer, docs/quality.md). Figures are means ± "
        "sample standard deviation over training seeds. A difference is beyond two standard "
        "errors when |mean - golfer's mean| > 2 sqrt(s^2/n + s_golfer^2/n_golfer). "
        "Verdict rule: confirmed when the claim's side is ahead beyond 2 SE on soft mAP or "
        "minADE and not behind beyond 2 SE on the other, refuted when the other side is, "
        "else not distinguishable.",
        *_stale_data_lines(meta),
        "",
        "Cost columns: parameters; training samples/s of the cells (one thread, beside another "
        "cell); FLOPs and the bytes of the tensors autograd saves in one training step of 32 "
        "full samples at the recipe's input size (16 agents, 64 polylines of 10 points; "
        "`bench/model_speed.py`'s runner).",
        "",
        "![soft mAP against training cost](images/ablations_cost.png)",
        "",
    ]
    lines += _claim_section("mnm", results, found["mnm"])
    lines += _claim_section("goal", results, found["goal"])
    lines += [*_claim_section("heads", results, found["heads"]), HEADS_NOTE, ""]
    lines += _claim_section("match", results, found["match"])
    lines += _claim_section("raw_match", results, found["raw_match"])
    lines += _ensemble_section(results, found["ensemble"])
    lines += _default_section(results)
    lines += quality.average_lines(results.get("variants", {}))
    return "\n".join(lines).rstrip() + "\n"


def _default_section(results: dict[str, Any]) -> list[str]:
    v = results.get("variants", {})
    ahead = [n for n in v if n != "golfer" and "golfer" in v and _ahead(v[n], v["golfer"])]
    lines = ["## Does the default follow the evidence?", ""]
    if not ahead:
        return [*lines, "No row is ahead of `golfer` beyond two standard errors.", ""]
    for name in ahead:
        why = DECISIONS.get(name, "not decided yet")
        lines.append(f"- `{name}` is ahead of `golfer` beyond two standard errors: {why}")
    return [*lines, ""]


def render_plot(results: dict[str, Any], path: Path) -> None:
    """Soft mAP against training cost for the MnM and attention rows (error bars: std over
    seeds): the floating-point operations of the whole run (load-independent) and the wall time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v, costs = results.get("variants", {}), results.get("cost", {})
    fig, (ax_flops, ax_wall) = plt.subplots(1, 2, figsize=(9.6, 4.0), dpi=110, sharey=True)
    for name in _PLOTTED:
        if name not in v:
            continue
        m, s = v[name]["mean"], v[name]["std"]
        style = {"fmt": "o" if name == "golfer" else "s", "capsize": 3, "label": name}
        gflops = costs.get(name, {}).get("train_gflops_per_step", math.nan)
        ax_flops.errorbar(
            gflops * m["train_steps"] / 1e3, m["soft_map"], yerr=s["soft_map"], **style
        )
        ax_wall.errorbar(
            m["train_wall_s"], m["soft_map"], xerr=s["train_wall_s"], yerr=s["soft_map"], **style
        )
    ax_flops.set_xlabel("training compute per seed (TFLOP, 32-sample steps at full size)")
    ax_wall.set_xlabel("training wall time per seed (s, one thread)")
    ax_flops.set_ylabel("soft mAP (validation)")
    fig.suptitle("MnM (golfer) against attention")
    for ax in (ax_flops, ax_wall):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


_PLOTTED = (
    "golfer",
    "attention",
    "attention_equal_time",
    "attention_extractors",
    "attention_interaction",
)


# --- main -------------------------------------------------------------------------------------


def _costs(results: dict[str, Any], log: Callable[[str], None]) -> None:
    """Fill ``results["cost"]`` for the rows with cells (each computed once)."""
    costs = results.setdefault("cost", {})
    for name in results.get("variants", {}):
        if name in costs or name not in VARIANTS:
            continue
        try:
            costs[name] = step_cost(VARIANTS[name].experiment())  # type: ignore[misc]
        except RuntimeError as exc:
            log(f"[ablations] no cost for {name}: {exc}")


def _update_ensemble(
    results: dict[str, Any], root: Path, benchmark: str, data_key: str, seeds: tuple[int, ...]
) -> None:
    """(Re)compute the ensemble rows when the ``golfer`` row has all ``seeds`` and they changed
    since the last computation (their cells' dates identify them)."""
    cells = results["cells"].get("golfer", {})
    if not all(cells.get(str(s), {}).get("data") == data_key for s in seeds):
        return
    source = [f"{s}@{cells[str(s)]['date']}" for s in seeds]
    if results.get("ensemble", {}).get("source") == source:
        return
    ensemble = ensemble_rows(root, benchmark, list(seeds))
    if ensemble is not None:
        results["ensemble"] = {"data": data_key, "source": source, **ensemble}


def _write(
    results: dict[str, Any],
    path: Path,
    data_key: str,
    doc: bool,
    root: Path | None = None,
    ensemble_seeds: tuple[int, ...] = quality.DEFAULT_SEEDS,
) -> None:
    """The results file (with the ensemble rows brought up to date), then the doc and plot."""
    if root is not None:
        _update_ensemble(results, root, path.stem, data_key, ensemble_seeds)
    quality.write_results(path, results, data_key)  # the summaries _costs reads
    _costs(results, lambda line: print(line, file=sys.stderr, flush=True))
    quality.write_results(path, results, data_key)
    if doc:
        DOC.write_text(render_doc(results))
        render_plot(results, PLOT)


def _todo(
    names: list[str], seeds: list[int], results: dict[str, Any], data_key: str, rerun: bool
) -> list[tuple[str, int]]:
    def done(name: str, seed: int) -> bool:
        return results["cells"].get(name, {}).get(str(seed), {}).get("data") == data_key

    return [(n, s) for n in names for s in seeds if rerun or not done(n, s)]


def _stamp(results: dict[str, Any], argv: list[str], data_key: str, spec: Any) -> None:
    results["meta"] = {
        "commit": quality._git_commit(),
        "machine": quality.machine(),
        "command": shlex.join(["python", "bench/ablations.py", *argv]),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "data": data_key,
        "data_description": (
            f"{spec.train_scenarios} training and {spec.val_scenarios} validation scenarios, "
            f"simulator fingerprint {quality.simulator_fingerprint()}"
        ),
    }


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="two rows, tiny data, temp files")
    parser.add_argument("--rows", help=f"comma-separated (known: {', '.join(ROWS)})")
    parser.add_argument("--seeds", help="comma-separated training seeds (default: 0,1,2)")
    parser.add_argument("--jobs", type=int, default=2, help="cells trained at once (default 2)")
    parser.add_argument("--workers", type=int, default=2, help="simulation/preprocess processes")
    parser.add_argument("--results", type=Path, default=None, help="results file")
    parser.add_argument("--render", action="store_true", help="only rewrite the doc and plot")
    args = parser.parse_args(argv)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    if args.render:
        results = quality.load_results(args.results or RESULTS)
        DOC.write_text(render_doc(results))
        render_plot(results, PLOT)
        print(json.dumps({"verdicts": verdicts(results), "doc": str(DOC)}))
        return 0
    names = quality._parse_list(args.rows) or list(QUICK_ROWS if args.quick else ROWS)
    unknown = [n for n in names if n not in ROWS]
    if unknown:
        parser.error(f"unknown row {unknown[0]!r} (known: {', '.join(ROWS)})")
    default_seeds = QUICK_SEEDS if args.quick else quality.DEFAULT_SEEDS
    seeds = [int(s) for s in quality._parse_list(args.seeds) or []] or list(default_seeds)
    temp = Path(tempfile.mkdtemp(prefix="golfer-ablations-"))
    try:
        if args.quick:
            root, spec, path = (
                quality.DATA_DIR / "quick",
                quality.QUICK_DATA,
                args.results or temp / "ablations.json",
            )
        else:
            root, spec, path = quality.DATA_DIR / "full", quality.FULL_DATA, args.results or RESULTS
        data_key = quality.prepare_data(root, spec, args.workers, log)
        results = quality.load_results(path)
        quality.drop_other_data(results, data_key, log)
        _stamp(results, argv, data_key, spec)
        doc = not args.quick and args.results is None
        run = quality._CellRun(
            root, args.workers, temp, quality.QUICK_STEPS if args.quick else None, path, data_key
        )
        rerun = args.rows is not None or args.seeds is not None
        for derived in (False, True):  # derived budgets read the cells of the first phase
            todo = _todo(
                [n for n in names if ROWS[n].derived == derived], seeds, results, data_key, rerun
            )
            quality.run_cells(
                todo,
                run,
                results,
                args.jobs,
                log,
                variants=VARIANTS,
                cell=ablation_cell,
                after_cell=lambda: _write(results, path, data_key, doc, root, default_seeds),
            )
        _write(results, path, data_key, doc, root, default_seeds)
    finally:
        shutil.rmtree(temp, ignore_errors=True)
    print(
        json.dumps(
            {
                "verdicts": verdicts(results),
                "rows": sorted(results.get("variants", {})),
                "results": str(path),
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
