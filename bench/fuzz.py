"""Fuzzing the scenario reader: every mutated file ends as a typed golfer error or valid scenarios.

Each case mutates a seed file (a real WOMD scenario, cropped to a few tracks and map features so
that a case costs milliseconds), writes it, and reads it with ``golfer.io.read_scenarios`` (with
and without ``skip_corrupt``, alternately). Every scenario the reader returns must pass
``golfer.scenario.scenario_problem`` and give finite features (``build_samples`` with
``all_agents``). Mutation kinds:

- ``frame``: random byte flips, overwrites, insertions, deletions or a truncation of the file bytes
  (the checksums catch most of them);
- ``payload``: the same on one record's data, framed again with valid checksums, so that the
  protobuf parser and the conversion see the damage;
- ``field``: one field of the decoded ``Scenario`` message set to a hostile value (NaN, inf,
  1e308, negative, extreme integers, odd strings), or one repeated entry duplicated or deleted;
- ``length``: a record whose length field claims up to 2**64 bytes, with a valid length checksum;
- ``gzip``: the file GZIP-compressed, then byte mutations of the compressed stream.

Outcomes: ``accepted`` (every returned scenario valid, features finite), ``typed`` (a
``GolferError``), ``other`` (any other exception, or an accepted scenario that is invalid or gives
non-finite features: a bug), ``hang`` (a case over ``--timeout-s``: a bug).

    python bench/fuzz.py [--cases N] [--seed S] [--timeout-s T] [--quick] [--out FILE]

Progress goes to stderr every 1,000 cases; the last line of output is one JSON object with the
counts, the cases per second, and the first failures (kind, seed, exception) to replay with
``--replay SEED``.
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import os
import platform
import signal
import struct
import subprocess
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SEED_FILE = REPO.parent / "shared" / "womd" / "motion_data_one_scenario.tfrecord"
KINDS = ("frame", "payload", "field", "length", "gzip")

_FLOATS = (
    math.nan,
    -math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e308,
    3.5e38,
    1.0e7 + 1.0,
    -1.0,
    -0.0,
    0.0,
    1e-310,
)
_INTS = (-1, 0, 1, 127, 128, 255, 256, 300, 2**31 - 1, -(2**31), 2**32 - 1, 2**63 - 1, -(2**63))
_STRINGS = ("", "\x00", "é" * 3, "x" * 5000, "../../etc/passwd", "a,b\nc")


class Hang(Exception):
    """A case ran past its time limit."""


def crop_seed(
    path: Path, max_tracks: int = 8, max_features: int = 40, max_points: int = 12
) -> bytes:
    """A small real scenario: the first tracks (with the SDC and tracks_to_predict) and map
    features (each with its first points), and two signal states per step."""
    from golfer.io import read_scenarios
    from golfer.io.convert import scenario_to_bytes
    from golfer.io.protos import scenario_pb2

    scenario = next(iter(read_scenarios(path)))
    msg = scenario_pb2.Scenario.FromString(scenario_to_bytes(scenario))
    keep = sorted(
        {msg.sdc_track_index, *(r.track_index for r in msg.tracks_to_predict)}
        | set(range(min(max_tracks, len(msg.tracks))))
    )
    remap = {old: new for new, old in enumerate(keep)}
    tracks = [msg.tracks[i] for i in keep]
    del msg.tracks[:]
    msg.tracks.extend(tracks)
    msg.sdc_track_index = remap[msg.sdc_track_index]
    for r in msg.tracks_to_predict:
        r.track_index = remap[r.track_index]
    del msg.map_features[max_features:]
    for feature in msg.map_features:
        which = feature.WhichOneof("feature_data")
        data = getattr(feature, which)
        for name in ("polyline", "polygon"):
            if hasattr(data, name):
                del getattr(data, name)[max_points:]
    for step in msg.dynamic_map_states:
        del step.lane_states[2:]
    return msg.SerializeToString()


def _frame(records: list[bytes]) -> bytes:
    from golfer.io.tfrecord import frame_record

    return b"".join(frame_record(r) for r in records)


def _bytes_mutation(rng: np.random.Generator, data: bytes) -> bytes:
    buf = bytearray(data)
    for _ in range(int(rng.integers(1, 5))):
        if not buf:
            break
        op = int(rng.integers(0, 5))
        pos = int(rng.integers(0, len(buf)))
        if op == 0:
            buf[pos] ^= 1 << int(rng.integers(0, 8))
        elif op == 1:
            buf[pos] = int(rng.integers(0, 256))
        elif op == 2:
            buf[pos:pos] = rng.integers(0, 256, int(rng.integers(1, 16)), np.uint8).tobytes()
        elif op == 3:
            del buf[pos : pos + int(rng.integers(1, 16))]
        else:
            del buf[pos:]
    return bytes(buf)


def _is_repeated(fd: Any) -> bool:
    if hasattr(fd, "is_repeated"):
        return bool(fd.is_repeated)
    return bool(fd.label == fd.LABEL_REPEATED)


def _random_leaf(rng: np.random.Generator, msg: Any) -> tuple[Any, Any, int | None] | None:
    """A random scalar field of a message, ``(message, field, index)``, by random descent (each
    set field equally likely at each level, so rare fields are hit as often as track states)."""
    for _ in range(64):
        fields = msg.ListFields()
        if not fields:
            return None
        fd, value = fields[int(rng.integers(0, len(fields)))]
        repeated = _is_repeated(fd)
        index = int(rng.integers(0, len(value))) if repeated else None
        if fd.message_type is None:
            return msg, fd, index
        msg = value[index] if repeated else value
    return None


def _random_container(rng: np.random.Generator, msg: Any) -> tuple[Any, Any] | None:
    """A random repeated field of a message, by random descent."""
    found = None
    for _ in range(64):
        fields = msg.ListFields()
        if not fields:
            break
        fd, value = fields[int(rng.integers(0, len(fields)))]
        repeated = _is_repeated(fd)
        if repeated:
            found = (msg, fd)
        if fd.message_type is None or (repeated and rng.random() < 0.5):
            break
        msg = value[int(rng.integers(0, len(value)))] if repeated else value
    return found


def _hostile_value(rng: np.random.Generator, fd: Any) -> Any:
    t = fd.type
    if t in (fd.TYPE_DOUBLE, fd.TYPE_FLOAT):
        if rng.random() < 0.8:
            return float(_FLOATS[int(rng.integers(0, len(_FLOATS)))])
        return float(rng.normal() * 10.0 ** int(rng.integers(0, 12)))
    if t == fd.TYPE_BOOL:
        return bool(rng.integers(0, 2))
    if t == fd.TYPE_STRING:
        return _STRINGS[int(rng.integers(0, len(_STRINGS)))]
    if t == fd.TYPE_BYTES:
        return rng.integers(0, 256, 8, np.uint8).tobytes()
    return int(_INTS[int(rng.integers(0, len(_INTS)))])


def _field_mutation(rng: np.random.Generator, payload: bytes) -> bytes:
    from golfer.io.protos import scenario_pb2

    msg = scenario_pb2.Scenario.FromString(payload)
    container = _random_container(rng, msg) if rng.random() < 0.25 else None
    if container is not None:
        parent, fd = container
        items = getattr(parent, fd.name)
        if len(items):
            i = int(rng.integers(0, len(items)))
            if rng.random() < 0.5:  # duplicate an entry
                if fd.message_type is not None:
                    items.add().CopyFrom(items[i])
                else:
                    items.append(items[i])
            else:
                del items[i]
        return msg.SerializeToString()
    for _ in range(20):  # a value the field's type cannot hold is drawn again
        leaf = _random_leaf(rng, msg)
        if leaf is None:
            continue
        parent, fd, index = leaf
        value = _hostile_value(rng, fd)
        try:
            if index is None:
                setattr(parent, fd.name, value)
            else:
                getattr(parent, fd.name)[index] = value
            break
        except (ValueError, TypeError, OverflowError):
            continue
    return msg.SerializeToString()


def _huge_length(rng: np.random.Generator, payload: bytes) -> bytes:
    from golfer.io.tfrecord import frame_record, masked_crc32c

    bits = int(rng.integers(20, 65))
    length = struct.pack("<Q", int(rng.integers(0, 2 ** min(bits, 63))) | (1 << (bits - 1)))
    bad = length + struct.pack("<I", masked_crc32c(length)) + payload[: int(rng.integers(0, 64))]
    return frame_record(payload) + bad + frame_record(payload)


_GZIP_CACHE: dict[bytes, bytes] = {}


def _gzipped(payload: bytes) -> bytes:
    if payload not in _GZIP_CACHE:
        _GZIP_CACHE[payload] = gzip.compress(_frame([payload]), mtime=0)
    return _GZIP_CACHE[payload]


def mutate(seed_payload: bytes, kind: str, case_seed: int) -> tuple[bytes, str]:
    """The mutated file bytes of one case, and a short description."""
    rng = np.random.default_rng(case_seed)
    if kind == "frame":
        return _bytes_mutation(rng, _frame([seed_payload, seed_payload])), "bytes of the file"
    if kind == "payload":
        return _frame([_bytes_mutation(rng, seed_payload)]), "bytes of the record, reframed"
    if kind == "field":
        return _frame([_field_mutation(rng, seed_payload)]), "a field of the message"
    if kind == "length":
        return _huge_length(rng, seed_payload), "a huge length with a valid checksum"
    if kind == "gzip":
        packed = _gzipped(seed_payload)
        return _bytes_mutation(rng, packed), "bytes of a GZIP file"
    raise ValueError(kind)


@dataclass
class Outcome:
    kind: str
    seed: int
    result: str  # accepted | typed | other | hang
    detail: str = ""


def _check_accepted(scenarios: list[Any], config: Any) -> str:
    """Empty if every scenario is valid and gives finite features, else what is wrong."""
    from golfer.data import build_samples
    from golfer.scenario import scenario_problem

    for s in scenarios:
        problem = scenario_problem(s)
        if problem:
            return f"accepted an invalid scenario: {problem}"
        for sample in build_samples(s, config, all_agents=True).samples:
            for name in ("agent_tokens", "road_tokens", "future_xy", "origin_xy"):
                if not np.isfinite(getattr(sample, name)).all():
                    return f"non-finite {name} in the features of track {sample.track_id}"
    return ""


def run_case(
    seed_payload: bytes, kind: str, case_seed: int, workdir: Path, timeout_s: float, config: Any
) -> Outcome:
    from golfer.errors import GolferError
    from golfer.io import ReadStats, read_scenarios

    data, _ = mutate(seed_payload, kind, case_seed)
    path = workdir / "case.tfrecord"
    path.write_bytes(data)
    skip = case_seed % 2 == 1
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        scenarios = list(read_scenarios(path, skip_corrupt=skip, stats=ReadStats()))
        problem = _check_accepted(scenarios, config)
        if problem:
            return Outcome(kind, case_seed, "other", problem)
        return Outcome(kind, case_seed, "accepted")
    except Hang:
        return Outcome(kind, case_seed, "hang", f"over {timeout_s} s")
    except GolferError as exc:
        return Outcome(kind, case_seed, "typed", type(exc).__name__)
    except Exception as exc:  # every other exception is a finding
        tb = traceback.format_exception(exc)
        return Outcome(kind, case_seed, "other", f"{type(exc).__name__}: {exc} | {tb[-2].strip()}")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _on_alarm(signum: int, frame: object) -> None:
    raise Hang


@dataclass
class FuzzReport:
    cases: int = 0
    results: Counter[str] = field(default_factory=Counter)
    by_kind: dict[str, Counter[str]] = field(default_factory=dict)
    failures: list[Outcome] = field(default_factory=list)
    seconds: float = 0.0

    def add(self, outcome: Outcome) -> None:
        self.cases += 1
        self.results[outcome.result] += 1
        self.by_kind.setdefault(outcome.kind, Counter())[outcome.result] += 1
        if outcome.result in ("other", "hang") and len(self.failures) < 50:
            self.failures.append(outcome)

    def to_dict(self) -> dict[str, Any]:
        return {
            "cases": self.cases,
            "accepted": self.results["accepted"],
            "typed_errors": self.results["typed"],
            "other_exceptions": self.results["other"],
            "hangs": self.results["hang"],
            "by_kind": {k: dict(v) for k, v in sorted(self.by_kind.items())},
            "cases_per_s": round(self.cases / self.seconds, 1) if self.seconds else None,
            "seconds": round(self.seconds, 1),
            "failures": [o.__dict__ for o in self.failures[:10]],
        }


def fuzz(
    seed_payload: bytes,
    cases: int,
    *,
    seed: int = 0,
    timeout_s: float = 10.0,
    progress: Callable[[FuzzReport], None] | None = None,
) -> FuzzReport:
    """Run ``cases`` mutations (kinds in turn, case seeds ``seed * 10**9 + i``)."""
    from golfer.data import FeatureConfig

    config = FeatureConfig()
    report = FuzzReport()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="golfer-fuzz-") as tmp:
        for i in range(cases):
            kind = KINDS[i % len(KINDS)]
            report.add(run_case(seed_payload, kind, seed * 10**9 + i, Path(tmp), timeout_s, config))
            if progress is not None and (i + 1) % 1000 == 0:
                report.seconds = time.perf_counter() - start
                progress(report)
    report.seconds = time.perf_counter() - start
    return report


def _commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True, check=True
        )
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout-s", type=float, default=10.0, help="per case; longer is a hang")
    parser.add_argument("--data", type=Path, default=DEFAULT_SEED_FILE, help="seed scenario file")
    parser.add_argument("--quick", action="store_true", help="2,000 cases (well under a minute)")
    parser.add_argument("--replay", type=int, default=None, metavar="CASE_SEED")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(REPO / "src"))
    payload = crop_seed(args.data)
    if args.replay is not None:
        from golfer.data import FeatureConfig

        kind = KINDS[(args.replay % 10**9) % len(KINDS)]
        with tempfile.TemporaryDirectory() as tmp:
            outcome = run_case(
                payload, kind, args.replay, Path(tmp), args.timeout_s, FeatureConfig()
            )
        print(json.dumps(outcome.__dict__))
        return 0
    cases = 2000 if args.quick else args.cases

    def progress(r: FuzzReport) -> None:
        print(
            f"fuzz: {r.cases}/{cases} cases, {dict(r.results)}, {r.cases / r.seconds:.0f}/s",
            file=sys.stderr,
            flush=True,
        )

    report = fuzz(payload, cases, seed=args.seed, timeout_s=args.timeout_s, progress=progress)
    result = {
        "benchmark": "fuzz",
        **report.to_dict(),
        "seed": args.seed,
        "seed_file": str(args.data),
        "commit": _commit(),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, {platform.platform()}",
        "command": "python bench/fuzz.py " + " ".join(argv if argv is not None else sys.argv[1:]),
    }
    text = json.dumps(result)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(text)
    return 0 if report.results["other"] == 0 and report.results["hang"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
