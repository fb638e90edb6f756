"""Speed of the WOMD metrics: groups/s of golfer.metrics against a per-group loop of our own.

A synthetic evaluation of N scenarios (default 1,000) with 64 tracks each, 8 targets per scenario
and 6 modes per target is timed three ways in the same run:

* ``evaluate_predictions`` end to end (Scenario + Predictions -> metrics, chunked accumulation);
* ``motion_metrics`` on the same data as one batch of official-op inputs (the array core);
* ``golfer_testing.reference_metrics.reference_motion_metrics``: a straightforward loop over groups
  (numpy inside each group), the baseline. It also cross-checks the values.

The official TensorFlow op is not installed here (it must never become a dependency); its figure is
reported as null. The last line of output is one JSON object.

Usage: python bench/metrics_speed.py [--quick] [--scenarios N] [--seed S]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from golfer.metrics import METRIC_NAMES, evaluate_predictions, motion_metrics
from golfer.predictions import Predictions
from golfer.scenario import MapFeatures, Scenario, Tracks, TrafficSignals

# The test helpers (random batches, the metrics oracle) live beside the tests, not in src/.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from golfer_testing.reference_metrics import reference_motion_metrics

NUM_TRACKS = 64
NUM_TARGETS = 8
NUM_MODES = 6
T = 91
R = TypeVar("R")


def synthetic(num_scenarios: int, seed: int) -> tuple[list[Scenario], Predictions]:
    """Scenarios of agents on smooth random paths in a 120 m square, and noisy predictions."""
    rng = np.random.default_rng(seed)
    scenarios = []
    sids, tids, types, trajs, scores = [], [], [], [], []
    steps = np.arange(T) - 10
    for i in range(num_scenarios):
        a = NUM_TRACKS
        speed = rng.uniform(0, 15, (a, 1))
        yaw = rng.normal(0, 0.02, (a, 1))
        heading = rng.uniform(-np.pi, np.pi, (a, 1)) + yaw * steps
        vx, vy = speed * np.cos(heading), speed * np.sin(heading)
        x = np.cumsum(vx * 0.1, axis=1) + rng.uniform(-60, 60, (a, 1))
        y = np.cumsum(vy * 0.1, axis=1) + rng.uniform(-60, 60, (a, 1))
        valid = rng.uniform(size=(a, T)) > 0.03
        valid[:NUM_TARGETS, 10] = True
        otype = rng.choice([1, 1, 1, 2, 3], a).astype(np.int8)
        ids = np.arange(a, dtype=np.int64) * 3 + 11
        f32 = lambda v: np.ascontiguousarray(v, np.float32)  # noqa: E731
        tracks = Tracks(
            ids=ids,
            object_types=otype,
            x=x,
            y=y,
            z=np.zeros((a, T)),
            length=f32(np.broadcast_to(rng.uniform(3.5, 5, (a, 1)), (a, T))),
            width=f32(np.broadcast_to(rng.uniform(1.5, 2.2, (a, 1)), (a, T))),
            height=np.ones((a, T), np.float32),
            heading=f32(heading),
            velocity_x=f32(vx),
            velocity_y=f32(vy),
            valid=valid,
        )
        sid = f"bench{i:05d}"
        scenarios.append(
            Scenario(
                scenario_id=sid,
                timestamps_seconds=np.arange(T) * 0.1,
                current_time_index=10,
                sdc_track_index=0,
                tracks=tracks,
                tracks_to_predict=np.arange(NUM_TARGETS, dtype=np.int64),
                tracks_to_predict_difficulty=np.ones(NUM_TARGETS, np.int8),
                objects_of_interest=np.zeros(0, np.int64),
                map=MapFeatures.empty(),
                signals=TrafficSignals.empty(T),
            )
        )
        fut = np.stack([x[:NUM_TARGETS, 11:], y[:NUM_TARGETS, 11:]], -1)  # (8, 80, 2)
        drift = np.cumsum(rng.normal(0, 0.15, (NUM_TARGETS, NUM_MODES, 80, 2)), axis=2)
        trajs.append((fut[:, None] + drift).astype(np.float32))
        p = rng.uniform(size=(NUM_TARGETS, NUM_MODES)).astype(np.float32)
        scores.append(p / p.sum(-1, keepdims=True))
        sids += [sid] * NUM_TARGETS
        tids += ids[:NUM_TARGETS].tolist()
        types += otype[:NUM_TARGETS].tolist()
    preds = Predictions(
        scenario_ids=np.array(sids),
        track_ids=np.array(tids, np.int64),
        object_types=np.array(types, np.int8),
        trajectories_xy=np.concatenate(trajs),
        scores=np.concatenate(scores),
    )
    return scenarios, preds


def op_batch(scenarios: list[Scenario], preds: Predictions) -> dict[str, Any]:
    """The same data as one batch of official-op inputs (targets are rows 8 i .. 8 i + 7)."""
    b = len(scenarios)
    gt = np.stack(
        [
            np.stack(
                [
                    s.tracks.x,
                    s.tracks.y,
                    s.tracks.length,
                    s.tracks.width,
                    s.tracks.heading,
                    s.tracks.velocity_x,
                    s.tracks.velocity_y,
                ],
                -1,
            )
            for s in scenarios
        ]
    ).astype(np.float32)
    sub = np.arange(15, 91, 5) - 11
    traj = preds.trajectories_xy[:, :, sub].reshape(b, NUM_TARGETS, NUM_MODES, 1, 16, 2)
    return {
        "prediction_trajectory": traj,
        "prediction_score": preds.scores.reshape(b, NUM_TARGETS, NUM_MODES),
        "ground_truth_trajectory": gt,
        "ground_truth_is_valid": np.stack([s.tracks.valid for s in scenarios]),
        "prediction_ground_truth_indices": np.broadcast_to(
            np.arange(NUM_TARGETS)[None, :, None], (b, NUM_TARGETS, 1)
        ).copy(),
        "prediction_ground_truth_indices_mask": np.ones((b, NUM_TARGETS, 1), bool),
        "object_type": np.stack([s.tracks.object_types for s in scenarios]).astype(np.int64),
    }


def best_of(fn: Callable[[], R], repeats: int) -> tuple[float, R]:
    """Fastest wall time of ``repeats`` calls (at least one) and the last call's result."""
    times = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 scenarios, one repeat")
    parser.add_argument("--scenarios", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    n = args.scenarios or (100 if args.quick else 1000)
    repeats = 1 if args.quick else 3

    scenarios, preds = synthetic(n, args.seed)
    batch = op_batch(scenarios, preds)
    groups = n * NUM_TARGETS

    t_eval, evaluated = best_of(lambda: evaluate_predictions(preds, scenarios), repeats)
    t_core, core = best_of(lambda: motion_metrics(**batch), repeats)
    t_ref, ref = best_of(lambda: reference_motion_metrics(**batch), 1)

    max_diff = max(float(np.abs(getattr(core, m) - getattr(ref, m)).max()) for m in METRIC_NAMES)
    max_diff_eval = max(
        float(np.abs(getattr(core, m) - getattr(evaluated, m)).max()) for m in METRIC_NAMES
    )
    summary = evaluated.summary
    print(
        f"{n} scenarios, {groups} groups ({NUM_MODES} modes, {NUM_TRACKS} tracks each)",
        file=sys.stderr,
    )
    print(
        f"evaluate_predictions: {t_eval:.3f} s  ({groups / t_eval:,.0f} groups/s)", file=sys.stderr
    )
    print(
        f"motion_metrics core:  {t_core:.3f} s  ({groups / t_core:,.0f} groups/s)", file=sys.stderr
    )
    print(f"per-group reference:  {t_ref:.3f} s  ({groups / t_ref:,.0f} groups/s)", file=sys.stderr)
    result = {
        "bench": "metrics_speed",
        "scenarios": n,
        "groups": groups,
        "modes": NUM_MODES,
        "tracks_per_scenario": NUM_TRACKS,
        "evaluate_groups_per_s": round(groups / t_eval, 1),
        "motion_metrics_groups_per_s": round(groups / t_core, 1),
        "reference_loop_groups_per_s": round(groups / t_ref, 1),
        "speedup_evaluate_vs_loop": round(t_ref / t_eval, 2),
        "speedup_core_vs_loop": round(t_ref / t_core, 2),
        "official_op_groups_per_s": None,
        "max_abs_diff_vs_reference": max_diff,
        "max_abs_diff_evaluate_vs_core": max_diff_eval,
        "soft_map": summary.soft_map,
        "quick": bool(args.quick),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
        "python": platform.python_version(),
        "numpy": np.__version__,
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
