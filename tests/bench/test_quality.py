"""The quality benchmark's bookkeeping (bench/quality.py): loss spikes and the host's CPU steal."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

import quality


def test_steal_fraction_is_the_stolen_share_of_the_ticks_between_readings() -> None:
    # 300 of 1,000 ticks stolen between the two readings.
    assert quality.steal_fraction((100, 5_000), (400, 6_000)) == 0.3


def test_steal_fraction_is_zero_without_ticks() -> None:
    assert quality.steal_fraction((0, 0), (0, 0)) == 0.0


def test_host_cpu_ticks_count_up() -> None:
    steal0, total0 = quality._host_cpu_ticks()
    steal1, total1 = quality._host_cpu_ticks()
    assert 0 <= steal0 <= steal1 and total0 <= total1
    assert steal0 <= total0


def test_a_loss_five_times_the_running_median_above_the_floor_is_a_spike() -> None:
    # Floor -1: the excess is 1 for every step but one, whose excess 6 > 5 x 1.
    losses = [0.0] * 20 + [5.0] + [0.0] * 5
    assert quality.count_loss_spikes(losses, warmup_steps=5, floor=-1.0) == 1
    # Excess 5 is not above 5 x 1.
    losses[20] = 4.0
    assert quality.count_loss_spikes(losses, warmup_steps=5, floor=-1.0) == 0


def test_spikes_during_warm_up_are_not_counted() -> None:
    losses = [0.0] * 3 + [100.0] + [0.0] * 10
    assert quality.count_loss_spikes(losses, warmup_steps=5, floor=-1.0) == 0


def _variant(soft_map: float) -> dict[str, object]:
    metrics = {"soft_map": soft_map, "min_ade": 1.5, "min_fde": 4.0, "miss_rate": 0.5}
    return {"seeds": [0, 1], "mean": metrics, "std": {k: 0.0 for k in metrics}}


def test_rows_of_the_earlier_data_that_the_current_lack_are_listed(tmp_path: Path) -> None:
    earlier = {
        "meta": {"data_description": "old simulator"},
        "cells": {"steps_4000": {"0": {"commit": "abcdef0123"}}},
        "variants": {
            "constant_velocity": _variant(0.2),
            "steps_4000": _variant(0.27),
            "golfer": _variant(0.28),
        },
    }
    path = tmp_path / "earlier.json"
    path.write_text(json.dumps(earlier))
    lines = quality.earlier_rows_lines({"golfer": {}, "constant_velocity": {}}, path)
    rows = [line for line in lines if line.startswith("| ") and "---" not in line]
    assert [r.split(" | ")[0] for r in rows[1:]] == [
        "| constant_velocity",
        "| steps_4000",
        "| golfer",
    ]
    assert "| steps_4000 | 2 | `abcdef0` | 0.270 ± 0.000 |" in rows[2]
    assert any("old simulator" in line for line in lines)
    # Nothing to say once every earlier row is in the current results.
    assert quality.earlier_rows_lines(dict.fromkeys(earlier["variants"]), path) == []


def test_without_an_earlier_results_file_nothing_is_listed(tmp_path: Path) -> None:
    assert quality.earlier_rows_lines({}, tmp_path / "absent.json") == []
