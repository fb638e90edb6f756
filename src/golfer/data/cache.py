"""The preprocessed sample cache: sharded, compact, memory-mapped, atomically written.

Layout of a cache directory::

    CACHE/cache.json              format version, FeatureConfig, all_agents, split
    CACHE/shards/NAME/shard.json  counts, skips, source file, dtype/shape/CRC-32C of each array
    CACHE/shards/NAME/*.bin       raw little-endian arrays (np.memmap-able)

A shard holds the samples of one input file, concatenated: per-sample arrays have N rows;
agent arrays have one row per agent of all samples (``agent_offsets`` (N + 1,) says whose), road
arrays one row per polyline (``road_offsets``). A shard is written into a temporary
directory (named after its host and process) and renamed into place, so a shard directory with
its ``shard.json`` is complete; a rerun verifies it (:func:`verify_shard`) and skips it.

Precision (measured by ``bench/preprocess_speed.py``): positions, velocities, sizes, sines and
speed limits are stored as fp16. Coordinates in the agent frame are bounded by the selection
radii (``FeatureConfig`` allows <= 200 m; with the defaults road points stay within ~130 m and
agent states mostly too, the always-kept SDC may be farther), and fp16 rounds to at most 3.1 cm
below 64 m and 6.3 cm below 256 m: far below WOMD's 0.5 m map spacing and box sizes. Unit
directions are int8 (about 0.5 degree). The regression target (the future) stays fp32 and the
frame (origin, heading) float64, so predictions map back to the world frame exactly.

Why per-sample features in the cache rather than building them on the fly from scenarios
(``bench/preprocess_speed.py``; figures in ``docs/benchmarks.md``): reading cached samples costs
about a third of the CPU of parsing and building them on the fly; both are far above the CPU
training rate, but a multi-GPU run would need ~3x more loader cores on the fly. With the default
tracks_to_predict targets the cache is well under half the raw TFRecord bytes. With ``all_agents`` (every valid agent a target, ~14-55 per scenario) it is 1-2x the raw
bytes, the price of not rebuilding features every epoch. Validation and inference build on the
fly (:func:`golfer.data.iter_scenario_batches`), so they need no cache.
"""

from __future__ import annotations

import json
import os
import shutil
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import google_crc32c
import numpy as np

from golfer.atomic import atomic_write_text, fsync_directory, owner_tag, stale_owner
from golfer.config import describe_differences, from_dict, to_dict
from golfer.constants import NUM_FUTURE_STEPS
from golfer.data.config import FeatureConfig
from golfer.data.sample import Sample
from golfer.data.tokens import (
    ROAD_DIRECTION,
    ROAD_POINT_DIM,
    ROAD_XY,
    encode_road_tokens,
    pack_agent_tokens,
    unpack_agent_tokens,
)
from golfer.errors import ConfigError, DataError

FORMAT_VERSION = 2
"""Version of the cache layout (``cache.json``) and of the shard layout below (``shard.json``).

Version 1 caches come in two shard layouts (padded fp16 tokens, then the compact one of
:data:`_ARRAYS`); both are refused and rebuilt rather than guessed between.
"""
CACHE_META = "cache.json"
SHARD_META = "shard.json"
SHARDS_DIR = "shards"

# Arrays of a shard: name -> (dtype, row kind). Rows are per "sample", per "agent", per valid
# agent "state", per "road" polyline, per valid road "point", or "offsets" (N + 1 per sample).
# Only valid states and points are stored (padding is rebuilt from the masks and counts), the
# time and valid channels of agent tokens are implied by the mask, and unit directions are
# stored as int8 (x 127, renormalised on reading): about half the bytes of padded fp16.
# The names are the on-disk format and stay as written ("agent_types" holds
# Sample.agent_object_types).
_ARRAYS: dict[str, tuple[str, str]] = {
    "agent_token_mask": ("bool", "agent"),
    "agent_types": ("int8", "agent"),
    "agent_is_sdc": ("bool", "agent"),
    "agent_states": ("float16", "state"),
    "road_point_count": ("int16", "road"),
    "road_kinds": ("int8", "road"),
    "road_types": ("int8", "road"),
    "road_signal_states": ("int8", "road"),
    "road_speed_limit_mps": ("float16", "road"),
    "road_xy": ("float16", "point"),
    "road_dir": ("int8", "point"),
    "future_xy": ("float32", "sample"),
    "future_mask": ("bool", "sample"),
    "origin_xy": ("float64", "sample"),
    "heading": ("float64", "sample"),
    "track_id": ("int64", "sample"),
    "object_type": ("int8", "sample"),
    "scenario_index": ("int32", "sample"),
    "agent_offsets": ("int64", "offsets"),
    "state_offsets": ("int64", "offsets"),
    "road_offsets": ("int64", "offsets"),
    "point_offsets": ("int64", "offsets"),
}
_DIR_SCALE = 127.0
_FP16_MAX = float(np.finfo(np.float16).max)


@dataclass(frozen=True)
class CacheMeta:
    """What a cache was built with."""

    feature_config: FeatureConfig
    all_agents: bool
    split: str
    format_version: int = FORMAT_VERSION

    def to_json(self) -> str:
        return json.dumps(
            {
                "format_version": self.format_version,
                "feature_config": to_dict(self.feature_config),
                "all_agents": self.all_agents,
                "split": self.split,
            },
            indent=2,
        )

    @classmethod
    def read(cls, cache_dir: Path) -> CacheMeta:
        path = cache_dir / CACHE_META
        try:
            data = json.loads(path.read_text())
        except FileNotFoundError:
            raise DataError(f"{cache_dir}: not a golfer cache (no {CACHE_META})") from None
        except (OSError, ValueError) as exc:
            raise DataError(f"{path}: cannot read cache metadata: {exc}") from None
        version = data.get("format_version") if isinstance(data, dict) else None
        if version != FORMAT_VERSION:
            raise DataError(
                f"{path}: cache format version {version}, this golfer reads {FORMAT_VERSION}; "
                "preprocess again into a fresh directory (or delete this one)"
            )
        try:
            return cls(
                feature_config=from_dict(FeatureConfig, data["feature_config"]),
                all_agents=bool(data["all_agents"]),
                split=str(data["split"]),
            )
        except (KeyError, TypeError, ConfigError) as exc:
            raise DataError(f"{path}: malformed cache metadata ({exc})") from None

    def check_compatible(self, other: CacheMeta, where: Path) -> None:
        """:class:`DataError` naming every difference between two caches' settings."""
        diffs = describe_differences(self.feature_config, other.feature_config)
        if self.all_agents != other.all_agents:
            diffs.append(f"all_agents: {self.all_agents} != {other.all_agents}")
        if self.split != other.split:
            diffs.append(f"split: {self.split} != {other.split}")
        if diffs:
            raise DataError(
                f"{where}: cache was built with other feature settings (requested != cached): "
                + "; ".join(diffs)
            )


def open_cache_for_writing(cache_dir: Path, meta: CacheMeta) -> None:
    """Create ``cache_dir`` with ``meta``, or check that an existing cache matches it."""
    cache_dir.mkdir(parents=True, exist_ok=True)
    (cache_dir / SHARDS_DIR).mkdir(exist_ok=True)
    if (cache_dir / CACHE_META).exists():
        meta.check_compatible(CacheMeta.read(cache_dir), cache_dir)
        return
    atomic_write_text(cache_dir / CACHE_META, meta.to_json())


@dataclass
class ShardStats:
    """Counts of one written shard (also its ``shard.json``)."""

    name: str
    source: str
    source_bytes: int
    scenarios: int = 0
    samples: int = 0
    skipped: Counter[str] = field(default_factory=Counter)
    seconds: float = 0.0
    bytes_on_disk: int = 0


class ShardWriter:
    """Streams samples into a temporary shard directory; :meth:`commit` renames it into place.

    Memory stays bounded: arrays are appended to their files as samples arrive.
    """

    def __init__(self, cache_dir: Path, name: str) -> None:
        self.final = cache_dir / SHARDS_DIR / name
        # Named after this process: a concurrent run never touches it (remove_stale_shard_temporaries).
        self.tmp = cache_dir / SHARDS_DIR / f"{TMP_PREFIX}{name}-{owner_tag()}"
        if self.tmp.exists():
            shutil.rmtree(self.tmp)
        self.tmp.mkdir(parents=True)
        self._files = {k: open(self.tmp / f"{k}.bin", "wb") for k in _ARRAYS}
        self._crc = dict.fromkeys(_ARRAYS, 0)
        self._rows = dict.fromkeys(_ARRAYS, 0)
        self._shapes: dict[str, tuple[int, ...]] = {}
        self._counts = dict.fromkeys(("agent", "state", "road", "point"), 0)
        self.scenario_ids: list[str] = []
        for name in ("agent_offsets", "state_offsets", "road_offsets", "point_offsets"):
            self._write(name, np.zeros(1, np.int64))

    def _write(self, name: str, array: np.ndarray) -> None:
        dtype = _ARRAYS[name][0]
        if dtype == "float16":
            # Saturate rather than overflow to inf: only an agent kept regardless of distance
            # (the SDC) can be over 65 km away, and the model must never see inf there.
            array = np.clip(array, -_FP16_MAX, _FP16_MAX)
        a = np.ascontiguousarray(array, dtype=dtype)
        tail = a.shape[1:]
        if self._shapes.setdefault(name, tail) != tail:
            raise DataError(
                f"shard {self.final.name}: {name} rows of shape {tail} after {self._shapes[name]}"
            )
        data = a.tobytes()
        self._files[name].write(data)
        self._crc[name] = google_crc32c.extend(self._crc[name], data)
        self._rows[name] += a.shape[0]

    def add(self, samples: list[Sample]) -> None:
        """Append the samples of one scenario."""
        if not samples:
            return
        self.scenario_ids.append(samples[0].scenario_id)
        scenario_index = len(self.scenario_ids) - 1
        parts: dict[str, list[np.ndarray]] = {name: [] for name in _ARRAYS}
        for s in samples:  # per sample: slicing into lists, one write per array below
            states = pack_agent_tokens(s.agent_tokens, s.agent_token_mask)
            points = s.road_tokens[s.road_token_mask]
            parts["agent_token_mask"].append(s.agent_token_mask)
            parts["agent_types"].append(s.agent_object_types)
            parts["agent_is_sdc"].append(s.agent_is_sdc)
            parts["agent_states"].append(states)
            parts["road_point_count"].append(s.road_token_mask.sum(axis=1))
            parts["road_kinds"].append(s.road_kinds)
            parts["road_types"].append(s.road_types)
            parts["road_signal_states"].append(s.road_signal_states)
            parts["road_speed_limit_mps"].append(s.road_speed_limit_mps)
            parts["road_xy"].append(points[:, ROAD_XY])
            parts["road_dir"].append(np.rint(points[:, ROAD_DIRECTION] * _DIR_SCALE))
            parts["future_xy"].append(s.future_xy[None])
            parts["future_mask"].append(s.future_mask[None])
            parts["origin_xy"].append(s.origin_xy[None])
            for kind, n in (
                ("agent", s.num_agents),
                ("state", len(states)),
                ("road", s.num_polylines),
                ("point", len(points)),
            ):
                self._counts[kind] += n
                parts[f"{kind}_offsets"].append(np.array([self._counts[kind]]))
        parts["heading"] = [np.array([s.heading for s in samples])]
        parts["track_id"] = [np.array([s.track_id for s in samples])]
        parts["object_type"] = [np.array([s.object_type for s in samples])]
        parts["scenario_index"] = [np.full(len(samples), scenario_index)]
        for name, arrays in parts.items():
            self._write(name, np.concatenate(arrays))

    def abort(self) -> None:
        for f in self._files.values():
            f.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def commit(self, stats: ShardStats) -> ShardStats:
        """Close the files, write ``shard.json`` and move the shard into place atomically."""
        for f in self._files.values():
            f.flush()
            os.fsync(f.fileno())
            f.close()
        arrays = {}
        for name, (dtype, _) in _ARRAYS.items():
            tail = self._shapes.get(name)
            if tail is None:  # no sample: shapes from the config are not needed to read it back
                tail = _empty_tail(name)
            arrays[name] = {
                "dtype": dtype,
                "shape": [self._rows[name], *tail],
                "crc32c": self._crc[name],
            }
        stats.samples = self._rows["track_id"]
        stats.bytes_on_disk = sum(p.stat().st_size for p in self.tmp.iterdir())
        meta = {
            "name": stats.name,
            "source": stats.source,
            "source_bytes": stats.source_bytes,
            "scenarios": stats.scenarios,
            "samples": stats.samples,
            "skipped": dict(stats.skipped),
            "seconds": stats.seconds,
            "scenario_ids": self.scenario_ids,
            "arrays": arrays,
        }
        text = json.dumps(meta)
        stats.bytes_on_disk += len(text)
        with open(self.tmp / SHARD_META, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        if self.final.exists():  # a concurrent run finished the same shard first
            shutil.rmtree(self.tmp)
        else:
            os.replace(self.tmp, self.final)
            fsync_directory(self.final.parent)
        return stats


def _empty_tail(name: str) -> tuple[int, ...]:
    return {
        "future_xy": (NUM_FUTURE_STEPS, 2),
        "future_mask": (NUM_FUTURE_STEPS,),
        "origin_xy": (2,),
    }.get(name, ())


def read_shard_meta(shard_dir: Path) -> dict[str, Any] | None:
    """The shard's metadata, checked against this version's layout; ``None`` if incomplete.

    Raises:
        DataError: naming the shard, when ``shard.json`` is unreadable or describes another
            layout (an array missing, unknown or of another dtype, counts that disagree).
    """
    path = shard_dir / SHARD_META
    try:
        data: dict[str, Any] = json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        raise DataError(f"{path}: unreadable shard metadata: {exc}") from None
    _check_shard_meta(path, data)  # JSON may hold anything: checked, not trusted
    return data


def _check_shard_meta(path: Path, data: Any) -> None:
    def bad(reason: str) -> DataError:
        return DataError(
            f"{path}: {reason}; the shard was written by another golfer version or is damaged "
            "(preprocess again into a fresh directory)"
        )

    if not isinstance(data, dict):
        raise bad("shard metadata is not a JSON object")
    missing = [k for k in ("samples", "scenario_ids", "arrays") if k not in data]
    if missing:
        raise bad(f"no {', '.join(missing)} in the shard metadata")
    arrays = data["arrays"]
    if not isinstance(arrays, dict):
        raise bad("'arrays' is not a JSON object")
    absent = sorted(set(_ARRAYS) - set(arrays))
    unknown = sorted(set(arrays) - set(_ARRAYS))
    if absent or unknown:
        parts = [f"missing arrays {', '.join(absent)}"] if absent else []
        parts += [f"unknown arrays {', '.join(unknown)}"] if unknown else []
        raise bad("; ".join(parts))
    try:
        samples = int(data["samples"])
        shapes = {name: [int(x) for x in spec["shape"]] for name, spec in arrays.items()}
        dtypes = {name: str(spec["dtype"]) for name, spec in arrays.items()}
    except (KeyError, TypeError, ValueError) as exc:
        raise bad(f"malformed array entry ({exc!r})") from None
    for name, (dtype, rows) in _ARRAYS.items():
        shape = shapes[name]
        if dtypes[name] != dtype:
            raise bad(f"array {name} is {dtypes[name]}, this layout stores {dtype}")
        if not shape or min(shape) < 0:
            raise bad(f"array {name} has shape {shape}")
        want = samples + 1 if rows == "offsets" else samples if rows == "sample" else None
        if want is not None and shape[0] != want:
            raise bad(f"array {name} has {shape[0]} rows for {samples} samples")
    if not isinstance(data["scenario_ids"], list):
        raise bad("'scenario_ids' is not a list")


TMP_PREFIX = ".tmp-"
_VERIFY_CHUNK = 1 << 24


def remove_stale_shard_temporaries(cache_dir: Path) -> list[Path]:
    """Remove the temporary shard directories of dead processes of this host; returns them.

    Those of running processes (a concurrent preprocess into the same cache) and of other hosts
    are left alone.
    """
    root = cache_dir / SHARDS_DIR
    removed = []
    for p in root.glob(f"{TMP_PREFIX}*") if root.is_dir() else []:
        tag = p.name.rpartition("-")[2]
        if stale_owner(tag):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


def verify_shard(shard_dir: Path) -> str | None:
    """What is wrong with a finished shard, or ``None`` when it is intact.

    Checks that every array file exists with the size ``shard.json`` gives, that its CRC-32C
    matches the one recorded when it was written (shards of earlier golfer versions have none),
    and that its floating-point values are finite. Reads the whole shard.
    """
    try:
        meta = read_shard_meta(shard_dir)
    except DataError as exc:
        return str(exc)
    if meta is None:
        return f"no {SHARD_META}"
    for name, spec in meta["arrays"].items():
        path = shard_dir / f"{name}.bin"
        shape = tuple(int(x) for x in spec["shape"])
        expected = int(np.prod(shape)) * np.dtype(spec["dtype"]).itemsize
        try:
            size = path.stat().st_size
        except OSError:
            return f"{path.name} is missing"
        if size != expected:
            return f"{path.name} has {size} bytes, {expected} expected"
        if expected == 0:
            continue
        data = np.memmap(path, dtype=np.uint8, mode="r")
        crc = spec.get("crc32c")
        if crc is not None:
            value = 0
            for start in range(0, data.size, _VERIFY_CHUNK):
                value = google_crc32c.extend(value, data[start : start + _VERIFY_CHUNK].tobytes())
            if value != int(crc):
                return f"{path.name} does not match its checksum"
        if np.dtype(spec["dtype"]).kind == "f":
            values = data.view(spec["dtype"])
            if not np.isfinite(values).all():
                return f"{path.name} holds non-finite values"
    return None


def finished_shards(cache_dir: Path) -> list[Path]:
    """Complete shard directories of a cache, sorted by name."""
    root = cache_dir / SHARDS_DIR
    if not root.is_dir():
        return []
    return sorted(
        p
        for p in root.iterdir()
        if p.is_dir() and not p.name.startswith(".") and (p / SHARD_META).exists()
    )


class ShardReader:
    """Random access to one shard's samples through memory maps."""

    def __init__(self, shard_dir: Path, points_per_polyline: int) -> None:
        meta = read_shard_meta(shard_dir)
        if meta is None:
            raise DataError(f"{shard_dir}: incomplete shard (no {SHARD_META})")
        self.path = shard_dir
        self.num_samples = int(meta["samples"])
        self.scenario_ids: list[str] = list(meta["scenario_ids"])
        self._v = points_per_polyline
        self._arrays: dict[str, np.ndarray] = {}
        for name, spec in meta["arrays"].items():
            shape = tuple(int(x) for x in spec["shape"])
            path = shard_dir / f"{name}.bin"
            expected = int(np.prod(shape)) * np.dtype(spec["dtype"]).itemsize
            try:
                size = path.stat().st_size
            except FileNotFoundError:
                raise DataError(f"{path}: missing shard array") from None
            if size != expected:
                raise DataError(f"{path}: {size} bytes, expected {expected} (truncated shard?)")
            if expected == 0:
                self._arrays[name] = np.zeros(shape, spec["dtype"])
            else:
                self._arrays[name] = np.memmap(path, dtype=spec["dtype"], mode="r", shape=shape)
        self._off = {
            k: np.asarray(self._arrays[f"{k}_offsets"]) for k in ("agent", "state", "road", "point")
        }
        # Offsets past the end of their arrays would surface as an IndexError deep in a loader.
        for name, (_, rows) in _ARRAYS.items():
            if rows in self._off and int(self._off[rows][-1]) != self._arrays[name].shape[0]:
                raise DataError(
                    f"{shard_dir}: {rows}_offsets end at {int(self._off[rows][-1])}, but {name} "
                    f"has {self._arrays[name].shape[0]} rows (damaged shard; preprocess again)"
                )

    def array(self, name: str) -> np.ndarray:
        """The shard's array ``name`` (memory-mapped), e.g. ``future_xy`` (n, 80, 2)."""
        return self._arrays[name]

    def _span(self, kind: str, i: int) -> slice:
        off = self._off[kind]
        return slice(int(off[i]), int(off[i + 1]))

    def sample(self, i: int) -> Sample:
        arr = self._arrays
        agents, states = self._span("agent", i), self._span("state", i)
        polylines, points = self._span("road", i), self._span("point", i)
        mask = np.array(arr["agent_token_mask"][agents])
        tokens = unpack_agent_tokens(np.asarray(arr["agent_states"][states]), mask)
        counts = np.asarray(arr["road_point_count"][polylines])
        road_mask = np.arange(self._v)[None] < counts[:, None]
        xy = np.asarray(arr["road_xy"][points], np.float32)
        direction = np.asarray(arr["road_dir"][points], np.float32)
        norm = np.linalg.norm(direction, axis=1, keepdims=True)
        direction = np.divide(direction, norm, out=np.zeros_like(direction), where=norm > 0)
        road = np.zeros((*road_mask.shape, ROAD_POINT_DIM), np.float32)
        road[road_mask] = encode_road_tokens(
            np.empty((len(xy), ROAD_POINT_DIM), np.float32),
            np.ones(len(xy), bool),
            xy=(xy[:, 0], xy[:, 1]),
            direction_xy=(direction[:, 0], direction[:, 1]),
        )
        return Sample(
            agent_tokens=tokens,
            agent_token_mask=mask,
            agent_object_types=np.array(arr["agent_types"][agents]),
            agent_is_sdc=np.array(arr["agent_is_sdc"][agents]),
            road_tokens=road,
            road_token_mask=road_mask,
            road_kinds=np.array(arr["road_kinds"][polylines]),
            road_types=np.array(arr["road_types"][polylines]),
            road_signal_states=np.array(arr["road_signal_states"][polylines]),
            road_speed_limit_mps=np.asarray(arr["road_speed_limit_mps"][polylines], np.float32),
            future_xy=np.array(arr["future_xy"][i]),
            future_mask=np.array(arr["future_mask"][i]),
            origin_xy=np.array(arr["origin_xy"][i]),
            heading=float(arr["heading"][i]),
            scenario_id=self.scenario_ids[int(arr["scenario_index"][i])],
            track_id=int(arr["track_id"][i]),
            object_type=int(arr["object_type"][i]),
        )
