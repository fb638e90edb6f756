"""``golfer inspect``: summarise the scenarios of WOMD Scenario (or tf.Example) TFRecord files."""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from golfer.scenario import Scenario

HELP = "summarise the scenarios of WOMD Scenario (or tf.Example) TFRecord files"
DESCRIPTION = """\
Print a summary of every scenario in FILE_OR_GLOB (a TFRecord file, plain or GZIP, a directory
or a glob pattern; quote globs): tracks by type, tracks to predict, SDC, steps, map features,
map points and dynamic map states. Several FILE_OR_GLOB arguments are read in order, so an
unquoted glob that the shell expands works too. Records may be WOMD Scenario protos or WOMD
tf.Examples (the dataset's tf_example files); a tf.Example holds no lane connectivity, and one
whose roadgraph fills every slot of its layout may have had its map cut to fit.

With --json, print one JSON object per scenario per line with the keys scenario_id, num_tracks,
tracks_by_type, tracks_to_predict, sdc_track_id, num_steps, current_time_index,
map_feature_counts, num_map_points and num_dynamic_map_states; a tf.Example's line adds
"source": "tf.Example" and "map_may_be_cut" (true or false).

examples:
  golfer inspect data/training.tfrecord-00000-of-01000
  golfer inspect 'data/validation/*.tfrecord*' --json > summary.jsonl
"""

_TYPE_NAMES = ("vehicle", "pedestrian", "cyclist")
_KIND_NAMES = ("lane", "road_line", "road_edge", "stop_sign", "crosswalk", "speed_bump", "driveway")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "paths",
        nargs="+",
        metavar="FILE_OR_GLOB",
        help="TFRecord file, directory or glob (several may be given)",
    )
    parser.add_argument("--json", action="store_true", help="one JSON object per scenario per line")
    parser.add_argument(
        "--skip-corrupt",
        action="store_true",
        help="skip corrupt records and non-Scenario records with a warning (default: stop)",
    )


def _type_name(value: int) -> str:
    from golfer.constants import ObjectType

    if ObjectType.VEHICLE <= value <= ObjectType.CYCLIST:
        return _TYPE_NAMES[value - ObjectType.VEHICLE]
    return "other"


def summarize(scenario: Scenario) -> dict[str, Any]:
    """The ``--json`` summary of one scenario, keys in the documented order."""
    import numpy as np

    from golfer.constants import NUM_MAP_FEATURE_KINDS, ObjectType

    types = scenario.tracks.object_types.astype(np.int64)
    by_type = {
        name: int(np.count_nonzero(types == ObjectType.VEHICLE + i))
        for i, name in enumerate(_TYPE_NAMES)
    }
    by_type["other"] = scenario.tracks.num_tracks - sum(by_type.values())
    kinds = np.bincount(scenario.map.kinds.astype(np.int64), minlength=NUM_MAP_FEATURE_KINDS)
    ids = scenario.tracks.ids
    return {
        "scenario_id": scenario.scenario_id,
        "num_tracks": scenario.tracks.num_tracks,
        "tracks_by_type": by_type,
        "tracks_to_predict": [
            {
                "track_id": int(ids[index]),
                "object_type": _type_name(int(types[index])),
                "difficulty": int(difficulty),
            }
            for index, difficulty in zip(
                scenario.tracks_to_predict.tolist(),
                scenario.tracks_to_predict_difficulty.tolist(),
            )
        ],
        "sdc_track_id": scenario.sdc_track_id if scenario.tracks.num_tracks else None,
        "num_steps": scenario.num_steps,
        "current_time_index": scenario.current_time_index,
        "map_feature_counts": {name: int(kinds[i]) for i, name in enumerate(_KIND_NAMES)},
        "num_map_points": int(scenario.map.points_xyz.values.shape[0]),
        "num_dynamic_map_states": scenario.signals.num_steps,
        **_source(scenario),
    }


def _source(scenario: Scenario) -> dict[str, Any]:
    """Where a scenario came from, if not a ``Scenario`` record (whose summary keeps the
    official keys only)."""
    from golfer.io.tf_example import METADATA_SOURCE
    from golfer.scenario import MAP_MAY_BE_CUT

    if scenario.metadata.get("source") != METADATA_SOURCE:
        return {}
    return {
        "source": METADATA_SOURCE,
        "map_may_be_cut": scenario.metadata.get(MAP_MAY_BE_CUT) == "true",
    }


def format_summary(summary: dict[str, Any], where: str) -> str:
    """A few readable lines for one scenario summary."""

    def counts(d: dict[str, int]) -> str:
        return ", ".join(f"{k} {v}" for k, v in d.items())

    targets = ", ".join(
        f"{t['track_id']} ({t['object_type']}, difficulty {t['difficulty']})"
        for t in summary["tracks_to_predict"]
    )
    return "\n".join(
        [
            f"scenario {summary['scenario_id']}  [{where}]",
            f"  steps              {summary['num_steps']} "
            f"(current index {summary['current_time_index']})",
            f"  tracks             {summary['num_tracks']} ({counts(summary['tracks_by_type'])})",
            f"  SDC track id       {summary['sdc_track_id']}",
            f"  tracks to predict  {len(summary['tracks_to_predict'])}: {targets or '-'}",
            f"  map features       {sum(summary['map_feature_counts'].values())} "
            f"({counts(summary['map_feature_counts'])})",
            f"  map points         {summary['num_map_points']}",
            f"  dynamic map states {summary['num_dynamic_map_states']}",
            *_source_lines(summary),
        ]
    )


def _source_lines(summary: dict[str, Any]) -> list[str]:
    if "source" not in summary:
        return []
    cut = (
        " (its roadgraph fills the layout: the map may be cut)" if summary["map_may_be_cut"] else ""
    )
    return [f"  record layout      {summary['source']}{cut}"]


def run(args: argparse.Namespace) -> int:
    from golfer.errors import DataError
    from golfer.io import ReadStats, iter_scenario_records

    stats = ReadStats()
    out = sys.stdout
    count = 0
    try:
        for path, index, scenario in iter_scenario_records(
            args.paths, skip_corrupt=args.skip_corrupt, stats=stats
        ):
            summary = summarize(scenario)
            if args.json:
                out.write(json.dumps(summary) + "\n")
            else:
                if count:
                    out.write("\n")
                out.write(format_summary(summary, f"{path}, record {index}") + "\n")
            count += 1
        out.flush()
    except BrokenPipeError:
        # The reader went away (`golfer inspect ... | head`): stop quietly, as Unix tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    if stats.skipped:
        print(
            f"golfer inspect: skipped {stats.skipped} corrupt record(s); read {count} scenario(s)",
            file=sys.stderr,
        )
    if count == 0:
        raise DataError(f"{' '.join(args.paths)}: no readable scenarios")
    if not args.json:
        print(f"{count} scenario(s)", file=sys.stderr)
    return 0
