"""How close the simulated default data is to the real WOMD files, by ``golfer stats``.

Simulates scenarios with the simulator of this checkout (or measures existing files with
--data), measures them and the real files of ../shared/womd (``REAL_FILES``) with ``golfer
stats``, and writes every distance (Wasserstein-1 for continuous statistics, Jensen-Shannon for categorical
ones) to --out, stamped with commit, machine, load and command. With --baseline (an earlier
result file of this script, e.g. the simulator before a change; repeat it for more columns) it
prints the before/after table that docs/data.md quotes, with each distance's ratio to the first
baseline; a baseline measured against other real files is measured again against this
result's, from its saved simulated histograms. The side-by-side table of both datasets (as
``golfer stats`` prints it) comes first; the last table sets each distance beside the distance
chance alone gives a reference of the real files' size (``golfer.stats.floor``).
--from-result reprints the tables and plots of a saved result without measuring.

    python bench/sim_vs_womd.py                     # 1,000 scenarios, 2 workers
    python bench/sim_vs_womd.py --quick             # 100 scenarios
    python bench/sim_vs_womd.py --data 'DIR/*' --data-from "84342bd: golfer simulate ..." \
        --out bench/results/sim_vs_womd_before.json
    python bench/sim_vs_womd.py --baseline bench/results/sim_vs_womd_before.json --plots docs/data
    python bench/sim_vs_womd.py --from-result bench/results/sim_vs_womd.json \
        --baseline before=bench/results/sim_vs_womd_before.json \
        --baseline 9bb0328=bench/results/sim_vs_womd_9bb0328.json

The last line printed is one JSON object with the headline figures.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from golfer.atomic import atomic_write_text
from golfer.stats import STATS, Dataset, DatasetStats, collect, dataset_paths, distances
from golfer.stats.floor import floor_quantiles, reference_sizes, sample_distances
from golfer.stats.plots import write_plots
from golfer.stats.report import format_table

REPO = Path(__file__).resolve().parents[1]
# The provenance helper lives beside the tests, not in src/.
sys.path.insert(0, str(REPO / "tests"))
from golfer_testing.stamp import stamp  # noqa: E402

REAL_FILES = (
    "motion_data_one_scenario.tfrecord",
    "womd_scenario_input.tfrecord",
    "motion_data_one_example.tfrecord",
)
"""The real files of ../shared/womd: two Scenario records and a tf.Example (whose map, cut to
fit its layout, is left out of the map statistics)."""


def _simulate(out: Path, n: int, workers: int, seed: int) -> tuple[dict[str, Any], float]:
    from golfer.sim import simulate

    summary = simulate(out, n, seed=seed, workers=workers, progress=False)
    print(summary.format(), file=sys.stderr)
    targets = max(summary.targets, 1)
    behaviour = {
        "targets": summary.targets,
        "share_targets_turning": round(summary.targets_turning / targets, 3),
        "share_targets_changing_lane": round(summary.targets_changing_lane / targets, 3),
        "share_targets_stopping": round(summary.targets_stopping / targets, 3),
    }
    return behaviour, summary.seconds


def _table(result: dict[str, Any], baselines: list[tuple[str, dict[str, Any]]]) -> str:
    """Markdown distance table; with baselines, one column each, the first is "before"."""
    after = result["distances"]
    if not baselines:
        rows = ["| statistic | distance | value |", "|---|---|---|"]
    else:
        names = " | ".join(label for label, _ in baselines)
        rows = [
            f"| statistic | distance | {names} | after | after / {baselines[0][0]} |",
            "|---|---|" + "---|" * (len(baselines) + 2),
        ]
    for spec in STATS:
        kind = "W1 " + spec.unit if spec.kind.value == "continuous" else "JS"
        a = after.get(spec.name)
        if not baselines:
            rows.append(f"| `{spec.name}` | {kind} | {_fmt(a)} |")
            continue
        earlier = [b["distances"].get(spec.name) for _, b in baselines]
        b = earlier[0]
        ratio = a / b if a is not None and b not in (None, 0) else None
        cols = " | ".join(_fmt(x) for x in earlier)
        rows.append(f"| `{spec.name}` | {kind} | {cols} | {_fmt(a)} | {_fmt(ratio)} |")
    return "\n".join(rows)


def _baseline(spec: str) -> tuple[str, dict[str, Any]]:
    """``LABEL=PATH`` or ``PATH`` (labelled by the commit that measured it)."""
    label, sep, path = spec.partition("=")
    if not sep:
        label, path = "", spec
    data = json.loads(Path(path).read_text())
    return label or str(data.get("commit", path)).removesuffix("+dirty"), data


def _against(result: dict[str, Any], baseline: dict[str, Any]) -> dict[str, Any]:
    """``baseline`` with its distances measured against ``result``'s real data: a baseline
    measured against other real files (e.g. before the tf.Example was read) is compared from its
    saved simulated histograms, so that ratios compare like with like."""
    real = result["stats"]["womd"]
    if baseline["stats"]["womd"] == real:
        return baseline
    reference = Dataset("womd", (), DatasetStats.from_json(real, where="womd"))
    sim = Dataset("sim", (), DatasetStats.from_json(baseline["stats"]["sim"], where="baseline"))
    again = {k: (v if math.isfinite(v) else None) for k, v in distances(reference, sim).items()}
    return {**baseline, "distances": again, "distances_as_saved": baseline["distances"]}


def _fmt(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    return f"{value:,.0f}" if abs(value) >= 1000 else f"{value:.3g}"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 scenarios (< 1 minute idle)")
    parser.add_argument("--scenarios", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--data", help="measure these simulated files instead of simulating")
    parser.add_argument(
        "--data-from", help="with --data: the commit and command that simulated it (recorded)"
    )
    parser.add_argument("--womd", default=str(REPO.parent / "shared" / "womd"))
    parser.add_argument(
        "--baseline",
        action="append",
        default=[],
        metavar="[LABEL=]JSON",
        help="earlier result JSON of this script; repeat for more columns, the first is the "
        "'before' that ratios are taken to (label: the commit that measured it, unless given)",
    )
    parser.add_argument("--out", default=str(REPO / "bench" / "results" / "sim_vs_womd.json"))
    parser.add_argument("--plots", help="write the real-vs-simulated overlay PNGs here")
    parser.add_argument(
        "--chance-draws",
        type=int,
        default=500,
        help="samples of the real files' size drawn from the simulated scenarios to measure the "
        "distance chance alone gives (golfer.stats.floor; 0: skip)",
    )
    parser.add_argument(
        "--from-result",
        metavar="JSON",
        help="measure nothing: print the tables (and --plots) of this earlier result file",
    )
    return parser


def _measure(args: argparse.Namespace) -> dict[str, Any]:
    n = 100 if args.quick else args.scenarios
    start = time.perf_counter()
    real_paths = [Path(args.womd) / name for name in REAL_FILES]
    real, _ = collect(real_paths, workers=1)
    behaviour: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="golfer-sim-vs-womd-") as tmp:
        if args.data:
            sim_paths = dataset_paths(args.data)
            sim_seconds = None
        else:
            behaviour, sim_seconds = _simulate(Path(tmp), n, args.workers, args.seed)
            sim_paths = dataset_paths(str(Path(tmp) / "*.tfrecord-*"))
        each: list[DatasetStats] = []
        sim, _ = collect(sim_paths, workers=args.workers, per_scenario=each)
    datasets = [Dataset("womd", tuple(real_paths), real), Dataset("sim", tuple(sim_paths), sim)]
    dist = distances(datasets[0], datasets[1])
    tracks_real = real.histograms["tracks_per_scenario"].mean
    tracks_sim = sim.histograms["tracks_per_scenario"].mean
    return {
        "bench": "sim_vs_womd",
        **stamp("bench/sim_vs_womd.py"),
        "data": args.data or f"simulated here: {n} scenarios, seed {args.seed}",
        "data_from": args.data_from if args.data else f"this commit, {args.workers} workers",
        "scenarios": {"womd": real.scenarios, "sim": sim.scenarios},
        "simulate_seconds": None if sim_seconds is None else round(sim_seconds, 1),
        "seconds": round(time.perf_counter() - start, 1),
        "tracks_per_scenario": {"womd": tracks_real, "sim": round(tracks_sim, 1)},
        "tracks_within_25_percent": abs(tracks_sim - tracks_real) <= 0.25 * tracks_real,
        **behaviour,
        "distances": {k: (v if math.isfinite(v) else None) for k, v in dist.items()},
        "chance": _chance(each, real, args.chance_draws, args.seed),
        "stats": {"womd": real.to_json(), "sim": sim.to_json()},
    }


def _chance(
    each: list[DatasetStats], real: DatasetStats, draws: int, seed: int
) -> dict[str, Any] | None:
    """Quantiles of the distance from samples of simulated scenarios to all of them, each
    statistic's samples as many scenarios as gave it samples in ``real``."""
    sizes = reference_sizes(real)
    if draws <= 0 or len(each) < real.scenarios:
        return None
    quantiles = (0.5, 0.9)
    values = floor_quantiles(sample_distances(each, sizes, draws, seed), quantiles)
    return {
        "sample_size": real.scenarios,
        "sample_sizes": {k: v for k, v in sizes.items() if v != real.scenarios},
        "draws": draws,
        "quantiles": list(quantiles),
        "values": values,
    }


def _chance_table(result: dict[str, Any], baseline: dict[str, Any] | None) -> str:
    """Each distance beside the distance chance alone gives a reference of the real files'
    size: under its upper quantile, the real files cannot tell the difference from none; with a
    baseline, whether half of the baseline's distance lies above the chance median (a halving
    the real files could show)."""
    chance = result.get("chance")
    if not chance:
        return "(no chance distances in this result: rerun with --chance-draws)"
    size, (q_lo, q_hi) = chance["sample_size"], chance["quantiles"]
    rows = [
        f"| statistic | after | chance p{q_lo * 100:.0f} ({size} scenes) | chance p{q_hi * 100:.0f} "
        "| within chance | half of before over chance median |",
        "|---|---|---|---|---|---|",
    ]
    for spec in STATS:
        after = result["distances"].get(spec.name)
        lo, hi = chance["values"].get(spec.name, [None, None])
        before = None if baseline is None else baseline["distances"].get(spec.name)
        within = _yes(after is not None and hi is not None and after <= hi)
        resolvable = "-" if before is None or lo is None else _yes(before / 2 > lo)
        rows.append(
            f"| `{spec.name}` | {_fmt(after)} | {_fmt(lo)} | {_fmt(hi)} | {within} | {resolvable} |"
        )
    fewer = chance.get("sample_sizes") or {}
    if fewer:
        groups: dict[int, list[str]] = {}
        for name, n in fewer.items():
            groups.setdefault(n, []).append(name)
        for n, names in sorted(groups.items()):
            rows.append(f"\n{n} scenes (those with samples of it) for: {', '.join(names)}")
    return "\n".join(rows)


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def _datasets(result: dict[str, Any]) -> list[Dataset]:
    return [
        Dataset(name, (), DatasetStats.from_json(result["stats"][name], where=name))
        for name in ("womd", "sim")
    ]


def _moving_table(result: dict[str, Any]) -> str:
    """Speed of the moving samples (above the first bin, 0.5 m/s) per type, from the
    histograms: where the speed distance comes from (still share, or how fast the rest move)."""
    rows = [
        "| type | still share womd | still share sim | moving median womd | moving median sim "
        "| moving p90 womd | moving p90 sim |",
        "|---|---|---|---|---|---|---|",
    ]
    for kind in ("vehicle", "pedestrian", "cyclist"):
        cols: dict[str, list[str]] = {"still": [], "median": [], "p90": []}
        for side in ("womd", "sim"):
            entry = result["stats"][side]["stats"][f"speed_mps.{kind}"]
            counts = np.asarray(entry["counts"], dtype=float)
            edges = np.asarray(entry["edges"], dtype=float)
            centres = (edges[:-1] + edges[1:]) / 2
            moving = counts[1:]
            cols["still"].append(f"{counts[0] / counts.sum():.1%}" if counts.sum() else "-")
            for key, q in (("median", 0.5), ("p90", 0.9)):
                at = np.searchsorted(np.cumsum(moving), q * moving.sum())
                cols[key].append(f"{centres[1:][at]:.2f} m/s" if moving.sum() else "-")
        rows.append(f"| {kind} | " + " | ".join(" | ".join(v) for v in cols.values()) + " |")
    return "\n".join(rows)


def _headline(result: dict[str, Any], baseline: dict[str, Any] | None) -> dict[str, Any]:
    headline = {k: v for k, v in result.items() if k not in ("distances", "stats", "chance")}
    if baseline is not None:
        ratios = [
            result["distances"][s.name] / baseline["distances"][s.name]
            for s in STATS
            if result["distances"].get(s.name) is not None
            and baseline["distances"].get(s.name) not in (None, 0)
        ]
        headline["statistics_at_most_half_of_before"] = sum(r <= 0.5 for r in ratios)
        headline["statistics_compared"] = len(ratios)
    chance = result.get("chance")
    if chance:
        pairs = [
            (result["distances"].get(s.name), chance["values"].get(s.name, [None, None])[1])
            for s in STATS
        ]
        headline["statistics_within_chance"] = sum(
            a is not None and hi is not None and a <= hi for a, hi in pairs
        )
    return headline


def main() -> None:
    args = _parser().parse_args()
    baselines = [_baseline(spec) for spec in args.baseline]
    if args.from_result:
        result = json.loads(Path(args.from_result).read_text())
    else:
        result = _measure(args)
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out, json.dumps(result) + "\n")  # one line: the histograms are long
    baselines = [(label, _against(result, data)) for label, data in baselines]
    datasets = _datasets(result)
    if args.plots:
        for path in write_plots(datasets, args.plots):
            print(path, file=sys.stderr)
    print(format_table(datasets))  # side by side, as `golfer stats` prints it
    print()
    print(_table(result, baselines))
    print()
    print(_moving_table(result))
    print()
    print(_chance_table(result, baselines[0][1] if baselines else None))
    print(json.dumps(_headline(result, baselines[0][1] if baselines else None)))


if __name__ == "__main__":
    main()
