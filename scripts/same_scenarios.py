"""Whether two simulated datasets hold the same scenarios, shard by shard.

Checks that a simulator change left the data alone: for every shard of ``A`` (``SPLIT.tfrecord-*``)
the shard of the same name in ``B`` must hold the same scenarios in the same order. Byte-equal
shards are equal; otherwise the scenarios are compared one by one, and with
``--rename-static-ids`` the static objects' track ids of ``B`` (those from
``golfer.sim.windows.STATIC_FIRST_ID``) are first renamed to ``A``'s, track by track (the tracks in
the same order, every other id equal): since the change that numbered them from that constant,
the only difference expected from an older simulator.

    python scripts/same_scenarios.py OLD_DIR NEW_DIR
    python scripts/same_scenarios.py OLD_DIR NEW_DIR --rename-static-ids --split validation

Prints one line per differing scenario, then a JSON summary; exits 1 if any differs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from golfer.io import read_scenarios, scenario_to_bytes
from golfer.scenario import Scenario
from golfer.sim.windows import STATIC_FIRST_ID


def renamed(a: Scenario, b: Scenario) -> Scenario | None:
    """``b`` with its static objects' ids renamed to ``a``'s; None if the tracks do not line up
    (other counts, or a simulated object's id differs)."""
    ids_a, ids_b = a.tracks.ids, b.tracks.ids
    static = ids_b >= STATIC_FIRST_ID
    if len(ids_a) != len(ids_b) or not np.array_equal(ids_a[~static], ids_b[~static]):
        return None
    name = dict(zip(ids_b.tolist(), ids_a.tolist(), strict=True))
    interest = np.array([name[i] for i in b.objects_of_interest.tolist()], dtype=np.int64)
    tracks = dataclasses.replace(b.tracks, ids=ids_a.copy())
    return dataclasses.replace(b, tracks=tracks, objects_of_interest=interest)


def same_shard(a: Path, b: Path, rename: bool) -> tuple[int, list[str]]:
    """(scenarios in ``a``, ids of those that differ from ``b``'s)."""
    if a.read_bytes() == b.read_bytes():
        return sum(1 for _ in read_scenarios([str(a)])), []
    left, right = list(read_scenarios([str(a)])), list(read_scenarios([str(b)]))
    if len(left) != len(right):
        return len(left), [f"{a.name}: {len(left)} scenarios against {len(right)}"]
    differ = []
    for x, y in zip(left, right, strict=True):
        z = renamed(x, y) if rename else y
        if z is None or scenario_to_bytes(x) != scenario_to_bytes(z):
            differ.append(x.scenario_id)
    return len(left), differ


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("a", type=Path, help="the first dataset's directory")
    parser.add_argument("b", type=Path, help="the second dataset's directory")
    parser.add_argument(
        "--split", default="training", help="shards SPLIT.tfrecord-* (default: %(default)s)"
    )
    parser.add_argument(
        "--rename-static-ids",
        action="store_true",
        help="rename B's static objects' ids to A's before comparing",
    )
    args = parser.parse_args(argv)
    shards = sorted(args.a.glob(f"{args.split}.tfrecord-*"))
    if not shards:
        print(f"error: {args.a}: no {args.split}.tfrecord-* shards", file=sys.stderr)
        return 2
    missing = [p.name for p in shards if not (args.b / p.name).is_file()]
    if missing:
        print(
            f"error: {args.b}: no shard {missing[0]} (and {len(missing) - 1} more)", file=sys.stderr
        )
        return 2
    total, differ = 0, []
    for shard in shards:
        count, bad = same_shard(shard, args.b / shard.name, args.rename_static_ids)
        total += count
        for scenario_id in bad:
            print(f"{shard.name}: {scenario_id} differs")
        differ += bad
    print(json.dumps({"shards": len(shards), "scenarios": total, "differing": len(differ)}))
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
