"""Check that files golfer writes parse with the official Waymo protos, and back.

golfer never depends on the official ``waymo-open-dataset`` package; this script runs it in a
separate interpreter where it is installed (e.g. a virtual environment with
``waymo-open-dataset-tf-2-12-0==1.6.7``) and compares what both sides decode:

    python scripts/check_wire_compat.py --official-python VENV/bin/python \\
        --scenarios 'data/*.tfrecord*' [--submission submission.tar.gz]

For each scenario record golfer re-serialises (read -> typed Scenario -> proto), the official
``Scenario`` parses it and its re-serialisation is parsed by golfer again; the typed arrays must
be equal. Submission shards must parse with the official ``MotionChallengeSubmission`` to the
same message. Prints one JSON object on the last line; exits 1 on any mismatch.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

# Runs inside the official interpreter: parse every record with the official protos, serialise
# again, and write the bytes back (deterministic serialisation on both sides).
_OFFICIAL = r"""
import sys
from waymo_open_dataset.protos import scenario_pb2, motion_submission_pb2
kind, src, dst = sys.argv[1:4]
cls = scenario_pb2.Scenario if kind == "scenario" else motion_submission_pb2.MotionChallengeSubmission
data = open(src, "rb").read()
out, pos = [], 0
while pos < len(data):
    n = int.from_bytes(data[pos:pos + 8], "little"); pos += 8
    msg = cls(); msg.ParseFromString(data[pos:pos + n]); pos += n
    blob = msg.SerializeToString(deterministic=True)
    out.append(len(blob).to_bytes(8, "little") + blob)
open(dst, "wb").write(b"".join(out))
"""


def _frame(blobs: list[bytes]) -> bytes:
    return b"".join(len(b).to_bytes(8, "little") + b for b in blobs)


def _unframe(data: bytes) -> list[bytes]:
    out, pos = [], 0
    while pos < len(data):
        n = int.from_bytes(data[pos : pos + 8], "little")
        out.append(data[pos + 8 : pos + 8 + n])
        pos += 8 + n
    return out


def _official_round_trip(python: str, kind: str, blobs: list[bytes]) -> list[bytes]:
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = Path(tmp) / "in.bin", Path(tmp) / "out.bin"
        src.write_bytes(_frame(blobs))
        subprocess.run([python, "-c", _OFFICIAL, kind, str(src), str(dst)], check=True)
        return _unframe(dst.read_bytes())


def _arrays_equal(a: object, b: object) -> bool:
    from dataclasses import fields, is_dataclass

    if is_dataclass(a) and is_dataclass(b):
        return all(
            _arrays_equal(getattr(a, f.name), getattr(b, f.name))
            for f in fields(a)
            if f.name != "metadata"
        )
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and np.array_equal(a, b, equal_nan=True)
    return a == b


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--official-python", required=True, help="interpreter with the official protos"
    )
    parser.add_argument("--scenarios", required=True, help="glob of Scenario TFRecord files")
    parser.add_argument("--submission", help="a submission .tar.gz written by golfer submit")
    args = parser.parse_args()

    from golfer.io import parse_scenario, read_scenarios, scenario_to_bytes
    from golfer.io.protos import submission_pb2

    scenarios = list(read_scenarios(args.scenarios))
    ours = [scenario_to_bytes(s) for s in scenarios]
    theirs = _official_round_trip(args.official_python, "scenario", ours)
    scenario_ok = [_arrays_equal(s, parse_scenario(b)) for s, b in zip(scenarios, theirs)]
    result: dict[str, object] = {
        "scenarios": len(scenarios),
        "scenarios_equal_after_official_round_trip": int(sum(scenario_ok)),
    }
    ok = all(scenario_ok) and len(theirs) == len(ours)
    if args.submission:
        with tarfile.open(args.submission) as tar:
            shards = [tar.extractfile(m).read() for m in tar.getmembers() if m.isfile()]  # type: ignore[union-attr]
        back = _official_round_trip(args.official_python, "submission", shards)
        same = []
        for mine, official in zip(shards, back):
            a, b = (
                submission_pb2.MotionChallengeSubmission(),
                submission_pb2.MotionChallengeSubmission(),
            )
            a.ParseFromString(mine)
            b.ParseFromString(official)
            same.append(a == b)
        result["submission_shards"] = len(shards)
        result["submission_shards_equal"] = int(sum(same))
        ok = ok and all(same) and len(back) == len(shards)
    result["ok"] = ok
    print(json.dumps(result))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
