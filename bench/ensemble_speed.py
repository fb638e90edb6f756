"""Ensemble speed: golfer's batched weighted k-means against per-target scikit-learn KMeans.

Five models x six modes per target (M = 30 modes of 80 steps) are clustered into six. The
baseline, in the same run, is scikit-learn's ``KMeans(n_clusters=6, n_init=1)`` with
``sample_weight`` on one target at a time, as a straightforward implementation does (limited to
one thread, its faster setting here). Both see the same random-walk trajectories; the JSON also holds the mean within-cluster weighted
squared distance of both, so that speed is not bought with worse clusters.

Usage: ``python bench/ensemble_speed.py [--quick] [--targets N]``; the last line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

from golfer.predict.ensemble import weighted_kmeans

NUM_MODELS, NUM_MODES, NUM_CLUSTERS, STEPS = 5, 6, 6, 80


def make_modes(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(N, 30, 80, 2) world-frame modes of 5 models around 6 shared intentions; (N, 30) weights."""
    rng = np.random.default_rng(seed)
    t = np.arange(1, STEPS + 1) * 0.1
    speed = rng.uniform(2, 15, (n, 1, 1))
    yaw_rate = rng.normal(0, 0.15, (n, NUM_MODES, 1))
    heading = yaw_rate * t[None, None]
    base = np.stack([np.cos(heading), np.sin(heading)], -1) * (speed * 0.1)[..., None]
    base = base.cumsum(axis=2)  # (N, 6, 80, 2)
    modes = np.repeat(base, NUM_MODELS, axis=1) + rng.normal(
        0, 0.3, (n, NUM_MODELS * NUM_MODES, 1, 2)
    )
    modes += rng.uniform(-5000, 5000, (n, 1, 1, 2))
    w = rng.dirichlet(np.ones(NUM_MODES), (n, NUM_MODELS)).reshape(n, -1) / NUM_MODELS
    return modes, w


def inertia(x: np.ndarray, w: np.ndarray, centres: np.ndarray, assignment: np.ndarray) -> float:
    """Mean over targets of the weighted squared distance of each mode to its centre."""
    rows = np.arange(x.shape[0])[:, None]
    d = ((x - centres[rows, assignment]) ** 2).sum(axis=(2, 3))
    return float((w * d).sum(axis=1).mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer targets (< 1 minute)")
    parser.add_argument("--targets", type=int, default=None, help="targets for golfer's ensemble")
    parser.add_argument(
        "--sklearn-targets", type=int, default=None, help="targets for the baseline"
    )
    args = parser.parse_args()
    n = args.targets or (2_000 if args.quick else 20_000)
    n_sk = args.sklearn_targets or (200 if args.quick else 1_000)
    modes, w = make_modes(n)

    weighted_kmeans(modes[:64], w[:64], NUM_CLUSTERS)  # warm-up (allocator, BLAS threads)
    t0 = time.perf_counter()
    result = weighted_kmeans(modes, w, NUM_CLUSTERS)
    ours_s = time.perf_counter() - t0
    ours_tps = n / ours_s

    from sklearn.cluster import KMeans
    from threadpoolctl import threadpool_limits

    sk_centres = np.zeros((n_sk, NUM_CLUSTERS, STEPS, 2))
    sk_assign = np.zeros((n_sk, NUM_MODELS * NUM_MODES), np.int64)
    # One thread: on 30 points per fit, OpenMP start-up costs more than it saves, and the
    # timing stays stable on a shared machine. This is the baseline's faster setting.
    limiter = threadpool_limits(limits=1)
    t0 = time.perf_counter()
    for i in range(n_sk):
        x = modes[i].reshape(NUM_MODELS * NUM_MODES, -1)
        km = KMeans(n_clusters=NUM_CLUSTERS, n_init=1, random_state=0).fit(x, sample_weight=w[i])
        sk_centres[i] = km.cluster_centers_.reshape(NUM_CLUSTERS, STEPS, 2)
        sk_assign[i] = km.labels_
    sk_s = time.perf_counter() - t0
    limiter.restore_original_limits()
    sk_tps = n_sk / sk_s

    print(
        f"golfer batched weighted k-means: {n} targets in {ours_s:.3f} s ({ours_tps:,.0f} targets/s)"
    )
    print(
        f"scikit-learn KMeans per target:  {n_sk} targets in {sk_s:.3f} s ({sk_tps:,.0f} targets/s)"
    )
    figures = {
        "bench": "ensemble_speed",
        "models": NUM_MODELS,
        "modes_per_model": NUM_MODES,
        "clusters": NUM_CLUSTERS,
        "targets": n,
        "sklearn_targets": n_sk,
        "ensemble_targets_per_s": round(ours_tps, 1),
        "sklearn_targets_per_s": round(sk_tps, 1),
        "speedup_vs_sklearn": round(ours_tps / sk_tps, 1),
        "iterations": result.iterations,
        "inertia_golfer": round(
            inertia(
                modes[:n_sk], w[:n_sk], result.trajectories_xy[:n_sk], result.assignment[:n_sk]
            ),
            4,
        ),
        "inertia_sklearn": round(inertia(modes[:n_sk], w[:n_sk], sk_centres, sk_assign), 4),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs",
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
