"""Speed and values of golfer.metrics against the official WOMD motion-metrics op, side by side.

The synthetic evaluation of ``bench/metrics_speed.py`` (N scenarios x 64 tracks x 8 targets x
6 modes; default N = 1,000) is built once as one batch of official-op inputs (B = N scenarios,
M = 8 groups of one agent each). ``golfer.metrics.motion_metrics`` runs on it in this process; the
official op ``waymo_open_dataset.metrics.ops.py_metrics_ops.motion_metrics`` runs on the very same
arrays in a subprocess of a separate interpreter (``--official-python``, a virtual environment with
``waymo-open-dataset-tf-2-12-0==1.6.7``; it must never become a dependency of golfer). Arrays
travel through a temporary ``.npz``; the config travels serialized (``config_serialized`` of the
golden fixture ``p01``, the challenge config, equal to ``CHALLENGE_CONFIG``).

Timing: best of several repeats for each side. The TensorFlow import and the op's first call
(graph/kernel set-up) are timed separately and excluded from the figure; the inputs are converted
to tensors once, before the timed calls, as golfer gets ready numpy arrays.

Values: one call holds the whole batch on both sides, so the op's per-call mAP and golfer's
pooled mAP cover the same groups and should agree; the max abs difference of each of the op's five
outputs is reported (soft mAP is not an op output).

Without ``--official-python`` (or if that interpreter does not exist) only golfer is timed and the
JSON says the official op is unavailable; the exit status is 0. The last line is one JSON object.

Usage:
    python bench/metrics_vs_official.py [--quick] [--scenarios N] [--repeats R] [--seed S]
        [--official-python /work/wod-venv/bin/python]

The ``--worker IN OUT`` mode is the official side; it runs under the official interpreter and needs
only numpy, TensorFlow and waymo_open_dataset (no golfer import on that path).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

OP_OUTPUTS = ("min_ade", "min_fde", "miss_rate", "overlap_rate", "mean_average_precision")
OP_ARGS = (
    "prediction_trajectory",
    "prediction_score",
    "ground_truth_trajectory",
    "ground_truth_is_valid",
    "prediction_ground_truth_indices",
    "prediction_ground_truth_indices_mask",
    "object_type",
)
CONFIG_CASE = "p01_real_gt_exact.npz"
DEFAULT_GOLDEN_DIR = Path("/work/shared/womd/metrics_golden")


def run_worker(in_path: Path, out_path: Path) -> int:
    """Official side: time the op on the arrays in ``in_path``; write outputs and timings."""
    t0 = time.perf_counter()
    import tensorflow as tf
    from waymo_open_dataset.metrics.ops import py_metrics_ops
    from waymo_open_dataset.protos import motion_metrics_pb2

    import_s = time.perf_counter() - t0
    data = np.load(in_path)
    config = motion_metrics_pb2.MotionMetricsConfig()
    config.ParseFromString(data["config_serialized"].tobytes())
    repeats = int(data["repeats"])
    with tf.device("/CPU:0"):
        tensors = {k: tf.convert_to_tensor(data[k]) for k in (*OP_ARGS, "object_id")}
        tensors["scenario_id"] = tf.convert_to_tensor(data["scenario_id"].astype(object))

    def call() -> list[np.ndarray]:
        out = py_metrics_ops.motion_metrics(config=config.SerializeToString(), **tensors)
        return [o.numpy() for o in out]

    t0 = time.perf_counter()
    call()
    first_call_s = time.perf_counter() - t0
    best, outputs = float("inf"), []
    for _ in range(repeats):
        t0 = time.perf_counter()
        outputs = call()
        best = min(best, time.perf_counter() - t0)
    tmp = out_path.with_name(out_path.name + ".tmp.npz")
    arrays: dict[str, Any] = dict(zip(OP_OUTPUTS, outputs))
    np.savez(
        tmp,
        **arrays,
        best_s=best,
        import_s=import_s,
        first_call_s=first_call_s,
        tf_version=tf.__version__,
        numpy_version=np.__version__,
        python_version=platform.python_version(),
    )
    os.replace(tmp, out_path)
    return 0


def run_official(
    python: Path, batch: dict[str, np.ndarray], config_serialized: np.ndarray, repeats: int
) -> dict[str, Any]:
    """Run the worker under ``python`` on ``batch``; its outputs and timings."""
    b, a = batch["object_type"].shape
    with tempfile.TemporaryDirectory(prefix="golfer-official-") as tmp:
        in_path, out_path = Path(tmp) / "inputs.npz", Path(tmp) / "outputs.npz"
        arrays: dict[str, Any] = dict(batch)
        np.savez(
            in_path,
            **arrays,
            object_id=np.broadcast_to(np.arange(a, dtype=np.int64), (b, a)).copy(),
            scenario_id=np.array([f"bench{i:05d}" for i in range(b)]),
            config_serialized=config_serialized,
            repeats=repeats,
        )
        cmd = [str(python), str(Path(__file__).resolve()), "--worker", str(in_path), str(out_path)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise RuntimeError(
                f"official worker failed (exit {proc.returncode}): {proc.stderr[-3000:]}"
            )
        with np.load(out_path) as out:
            return {k: out[k] for k in out.files}


def best_of(fn, repeats: int) -> tuple[float, Any]:  # type: ignore[no-untyped-def]
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 scenarios, 2 repeats")
    parser.add_argument("--scenarios", type=int, default=None, help="default 1000 (100 quick)")
    parser.add_argument("--repeats", type=int, default=None, help="default 5 (2 quick)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--official-python", type=Path, default=None)
    parser.add_argument("--golden-dir", type=Path, default=DEFAULT_GOLDEN_DIR)
    parser.add_argument(
        "--worker", nargs=2, type=Path, metavar=("IN", "OUT"), help=argparse.SUPPRESS
    )
    args = parser.parse_args()
    if args.worker:
        return run_worker(*args.worker)

    # golfer is imported here only: the worker path runs in an interpreter without it.
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from metrics_speed import NUM_MODES, NUM_TARGETS, NUM_TRACKS, op_batch, synthetic

    from golfer.metrics import CHALLENGE_CONFIG, motion_metrics

    n = args.scenarios or (100 if args.quick else 1000)
    repeats = args.repeats or (2 if args.quick else 5)
    scenarios, preds = synthetic(n, args.seed)
    batch = op_batch(scenarios, preds)
    del scenarios, preds
    groups = n * NUM_TARGETS

    motion_metrics(**batch, config=CHALLENGE_CONFIG)  # warm-up, like the op's first call
    t_golfer, ours = best_of(lambda: motion_metrics(**batch, config=CHALLENGE_CONFIG), repeats)
    print(f"{n} scenarios, {groups} groups, {NUM_MODES} modes, best of {repeats}", file=sys.stderr)
    print(
        f"golfer.metrics:  {t_golfer:.3f} s  ({groups / t_golfer:,.0f} groups/s)", file=sys.stderr
    )
    result: dict[str, Any] = {
        "bench": "metrics_vs_official",
        "scenarios": n,
        "groups": groups,
        "modes": NUM_MODES,
        "tracks_per_scenario": NUM_TRACKS,
        "repeats": repeats,
        "golfer_s": round(t_golfer, 4),
        "golfer_groups_per_s": round(groups / t_golfer, 1),
    }

    python = args.official_python
    if python is None or not python.exists():
        why = "no --official-python given" if python is None else f"{python} does not exist"
        print(f"official op unavailable ({why}); golfer figure only", file=sys.stderr)
        result.update(
            official="unavailable",
            official_reason=why,
            official_groups_per_s=None,
            speedup_vs_official=None,
            max_abs_diff=None,
        )
        print(json.dumps(result))
        return 0

    with np.load(args.golden_dir / CONFIG_CASE) as golden:
        config_serialized = golden["config_serialized"]
    official = run_official(python, batch, config_serialized, repeats)
    t_official = float(official["best_s"])
    max_abs_diff = {
        m: float(np.abs(np.asarray(getattr(ours, m), np.float64) - official[m]).max())
        for m in OP_OUTPUTS
    }
    print(
        f"official op:     {t_official:.3f} s  ({groups / t_official:,.0f} groups/s; "
        f"import {float(official['import_s']):.1f} s, first call "
        f"{float(official['first_call_s']):.2f} s, not counted)",
        file=sys.stderr,
    )
    print(f"speedup vs official: {t_official / t_golfer:.2f}x", file=sys.stderr)
    print(f"max abs diff: {max_abs_diff}", file=sys.stderr)
    result.update(
        official="ran",
        official_s=round(t_official, 4),
        official_groups_per_s=round(groups / t_official, 1),
        speedup_vs_official=round(t_official / t_golfer, 2),
        official_import_s=round(float(official["import_s"]), 2),
        official_first_call_s=round(float(official["first_call_s"]), 3),
        max_abs_diff=max_abs_diff,
        official_values={m: official[m].round(6).tolist() for m in OP_OUTPUTS},
        golfer_values={m: np.asarray(getattr(ours, m)).round(6).tolist() for m in OP_OUTPUTS},
        official_python=str(python),
        official_tf=str(official["tf_version"]),
        official_numpy=str(official["numpy_version"]),
        python=platform.python_version(),
        numpy=np.__version__,
        quick=bool(args.quick),
    )
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
