"""The ablation benchmark's statistics (bench/ablations.py): differences against two standard errors."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

import ablations


def _variant(soft_map: list[float], min_ade: list[float]) -> dict[str, Any]:
    def stats(xs: list[float]) -> tuple[float, float]:
        mean = sum(xs) / len(xs)
        std = math.sqrt(sum((x - mean) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
        return mean, std

    (sm, ss), (am, as_) = stats(soft_map), stats(min_ade)
    return {
        "seeds": list(range(len(soft_map))),
        "mean": {"soft_map": sm, "min_ade": am},
        "std": {"soft_map": ss, "min_ade": as_},
    }


def test_compare_is_the_difference_against_two_standard_errors() -> None:
    row = _variant([0.30, 0.32, 0.34], [1.0, 1.0, 1.0])  # mean 0.32, std 0.02
    ref = _variant([0.26, 0.26, 0.26], [1.0, 1.0, 1.0])  # std 0
    t = ablations.compare(row, ref, "soft_map", higher=True)
    assert t["diff"] == pytest.approx(0.06)
    assert t["two_se"] == pytest.approx(2 * 0.02 / math.sqrt(3))  # 0.0231
    assert t["beyond"] is True and t["better"] is True
    close = _variant([0.31, 0.32, 0.33], [1.0, 1.0, 1.0])
    assert ablations.compare(close, row, "soft_map", higher=True)["beyond"] is False
    one_seed = _variant([0.9], [0.1])
    assert ablations.compare(one_seed, ref, "soft_map", higher=True)["beyond"] is None


def test_verdicts_follow_the_rule() -> None:
    golfer = _variant([0.30, 0.31, 0.32], [1.50, 1.55, 1.60])
    worse = _variant([0.20, 0.21, 0.22], [1.50, 1.55, 1.60])
    mixed = _variant([0.40, 0.41, 0.42], [2.50, 2.55, 2.60])  # ahead on one, behind on the other
    v = {"golfer": golfer, "attention": worse, "attention_equal_time": worse}
    assert (
        ablations.verdict_against(["attention", "attention_equal_time"], "golfer", v) == "confirmed"
    )
    v["attention_equal_time"] = golfer
    assert ablations.verdict_against(["attention", "attention_equal_time"], "golfer", v) == (
        "not distinguishable"
    )
    assert (
        ablations.verdict_against(["goal_off"], "golfer", {"golfer": golfer}) == "not measured yet"
    )
    assert ablations.verdict_against(
        ["goal_off"], "golfer", {"golfer": golfer, "goal_off": mixed}
    ) == ("not distinguishable")
    assert ablations.verdict_against(
        ["goal_off"], "attention", {"attention": worse, "goal_off": golfer}
    ) == ("refuted")


def test_mnm_verdict_reads_both_halves_of_the_claim() -> None:
    golfer = _variant([0.30, 0.31, 0.32], [1.50, 1.55, 1.60])
    level = _variant([0.30, 0.31, 0.32], [1.50, 1.55, 1.60])
    worse = _variant([0.20, 0.21, 0.22], [1.50, 1.55, 1.60])
    better = _variant([0.40, 0.41, 0.42], [1.50, 1.55, 1.60])
    v = {"golfer": golfer, "attention": level}
    assert ablations.mnm_verdict(v) == "not measured yet"
    # Level at equal parameters, behind at equal wall time: no less expressive, and cheaper.
    v["attention_equal_time"] = worse
    assert ablations.mnm_verdict(v) == "confirmed"
    v["attention_equal_time"] = level
    assert ablations.mnm_verdict(v) == "not distinguishable"
    v["attention"] = better
    assert ablations.mnm_verdict(v) == "refuted"


def test_ensemble_verdict_against_the_single_models_mean() -> None:
    singles = [{"soft_map": s, "min_ade": 1.6} for s in (0.30, 0.31, 0.32)]
    better = {"singles": singles, "kmeans": {"soft_map": 0.35, "min_ade": 1.6}}
    assert ablations.ensemble_verdict(better) == "confirmed"
    within = {"singles": singles, "kmeans": {"soft_map": 0.315, "min_ade": 1.6}}
    assert ablations.ensemble_verdict(within) == "not distinguishable"
    worse = {"singles": singles, "kmeans": {"soft_map": 0.31, "min_ade": 2.0}}
    assert ablations.ensemble_verdict(worse) == "refuted"
    assert ablations.ensemble_verdict(None) == "not measured yet"
