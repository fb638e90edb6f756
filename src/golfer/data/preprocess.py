"""Scenario files to a sample cache: one shard per input file, parallel, resumable.

``num_shards``/``shard_index`` split the input files between machines (Slurm arrays, Kubernetes
jobs): machine ``i`` takes the files ``j`` with ``j % num_shards == i``; all may write into the
same cache directory. ``workers`` processes share one machine's files.
"""

from __future__ import annotations

import hashlib
import logging
import multiprocessing as mp
import queue
import shutil
import signal
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from golfer.config import check_split
from golfer.data.cache import (
    CacheMeta,
    ShardStats,
    ShardWriter,
    finished_shards,
    open_cache_for_writing,
    read_shard_meta,
    remove_stale_shard_temporaries,
    verify_shard,
)
from golfer.data.config import FeatureConfig
from golfer.data.features import build_samples
from golfer.data.sample import SKIP_CORRUPT_RECORD
from golfer.errors import ConfigError, DataError

log = logging.getLogger(__name__)


@dataclass
class PreprocessSummary:
    """What a preprocess run did; ``total_*`` count the whole cache (earlier runs too)."""

    cache_dir: str
    input_files: int
    shards_written: int = 0
    shards_resumed: int = 0
    shards_rebuilt: int = 0
    corrupt_records: list[str] = field(default_factory=list)
    scenarios: int = 0
    samples: int = 0
    skipped: Counter[str] = field(default_factory=Counter)
    seconds: float = 0.0
    source_bytes: int = 0
    total_samples: int = 0
    total_bytes_on_disk: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "cache_dir": self.cache_dir,
            "input_files": self.input_files,
            "shards_written": self.shards_written,
            "shards_resumed": self.shards_resumed,
            "shards_rebuilt": self.shards_rebuilt,
            "corrupt_records": self.corrupt_records,
            "scenarios": self.scenarios,
            "samples": self.samples,
            "skipped": dict(sorted(self.skipped.items())),
            "seconds": round(self.seconds, 3),
            "source_bytes": self.source_bytes,
            "total_samples": self.total_samples,
            "total_bytes_on_disk": self.total_bytes_on_disk,
        }

    def format(self) -> str:
        skipped = ", ".join(f"{k} {v}" for k, v in sorted(self.skipped.items())) or "none"
        rate = self.scenarios / self.seconds if self.seconds > 0 else 0.0
        return "\n".join(
            [
                f"cache:     {self.cache_dir}",
                f"shards:    {self.shards_written} written, {self.shards_resumed} already done "
                f"(of {self.input_files} input files for this machine)"
                + (
                    f", {self.shards_rebuilt} damaged or outdated rebuilt"
                    if self.shards_rebuilt
                    else ""
                ),
                f"scenarios: {self.scenarios} ({rate:.1f}/s)",
                f"samples:   {self.samples}",
                f"skipped:   {skipped}",
                *(f"  corrupt: {line}" for line in self.corrupt_records[:10]),
                *(
                    [f"  ... and {len(self.corrupt_records) - 10} more corrupt records"]
                    if len(self.corrupt_records) > 10
                    else []
                ),
                f"time:      {self.seconds:.1f} s",
                f"on disk:   {self.total_bytes_on_disk / 1e6:.1f} MB for {self.total_samples} samples "
                f"in the whole cache",
            ]
        )


def input_fingerprint(path: Path) -> str:
    """A content identity of an input file, cheap to compute for plain TFRecord files.

    Plain files: SHA-1 of every record's length and data CRC-32C (4 + 8 bytes per record, read
    by seeking), so a changed record changes it without reading the data. GZIP files and files
    whose framing is broken: SHA-1 of the whole content.
    """
    from golfer.io.tfrecord import FOOTER_BYTES, HEADER_BYTES, detect_compression

    h = hashlib.sha1()
    try:
        size = path.stat().st_size
        if detect_compression(path) is None:
            h.update(b"records:")
            with open(path, "rb") as f:
                pos = 0
                while pos + HEADER_BYTES <= size:
                    f.seek(pos)
                    head = f.read(HEADER_BYTES)
                    length = int.from_bytes(head[:8], "little")
                    end = pos + HEADER_BYTES + length + FOOTER_BYTES
                    if end > size:
                        break
                    f.seek(end - FOOTER_BYTES)
                    h.update(head + f.read(FOOTER_BYTES))
                    pos = end
                if pos == size:
                    return h.hexdigest()
            h = hashlib.sha1()
        h.update(b"bytes:")
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 24), b""):
                h.update(block)
    except OSError as exc:
        raise DataError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return h.hexdigest()


def _stem(path: Path) -> str:
    return path.name.replace(".", "_")[:80]


def shard_name(path: Path) -> str:
    """The shard name of an input file: its name and content (:func:`input_fingerprint`).

    A repaired or replaced input gets a new name, so its old shard is not taken for it.
    """
    return f"{_stem(path)}-{input_fingerprint(path)[:16]}"


_progress: Any = None  # worker-side queue for per-scenario progress


class _InlineProgress:
    """Scenario counts shown on the bar when shards are built in this process."""

    def __init__(self, bar: Any) -> None:
        self.bar = bar
        self.scenarios = 0

    def put(self, n: int) -> None:
        self.scenarios += n
        if self.scenarios % 20 == 0:
            self.bar.set_postfix(scenarios=self.scenarios)


def _init_worker(progress: Any) -> None:
    global _progress
    _progress = progress
    if progress is not None and not isinstance(progress, _InlineProgress):
        _die_with_parent()


def _die_with_parent() -> None:
    """Worker processes end when the main process dies, even by SIGKILL (Linux)."""
    if sys.platform != "linux":
        return
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


@dataclass(frozen=True)
class _ShardSettings:
    """What every shard of one run is built with (picklable: it travels to the workers)."""

    cache: Path
    config: FeatureConfig
    all_agents: bool
    skip_corrupt: bool


def _process_file(path: Path, name: str, settings: _ShardSettings) -> tuple[ShardStats, list[str]]:
    """Build and write one shard (runs in a worker process or inline).

    Returns the shard's counts and one line per corrupt record skipped (``skip_corrupt``).
    """
    from golfer.io import ReadStats, iter_scenario_records

    start = time.perf_counter()
    stats = ShardStats(name=name, source=str(path), source_bytes=path.stat().st_size)
    writer = ShardWriter(settings.cache, name)
    read_stats = ReadStats()
    try:
        # Without skip_corrupt the reader raises on the first corrupt record or invalid scenario,
        # naming file and record; with it, both are skipped and count as SKIP_CORRUPT_RECORD.
        records = iter_scenario_records(path, skip_corrupt=settings.skip_corrupt, stats=read_stats)
        for _, index, scenario in records:
            try:
                result = build_samples(scenario, settings.config, all_agents=settings.all_agents)
                writer.add(result.samples)
            except DataError as exc:
                # A plain DataError, not a RecordError: it must survive pickling out of a worker.
                raise DataError(
                    f"{path}, record {index} (scenario {scenario.scenario_id}): {exc}"
                ) from exc
            stats.scenarios += 1
            stats.skipped.update(result.skipped)
            if _progress is not None:
                _progress.put(1)
    except BaseException:
        writer.abort()
        raise
    if read_stats.skipped:
        stats.skipped[SKIP_CORRUPT_RECORD] += read_stats.skipped
    stats.seconds = time.perf_counter() - start
    return writer.commit(stats), read_stats.messages


def _build_inline(
    todo: list[tuple[Path, str]],
    settings: _ShardSettings,
    bar: Any,
    results: list[tuple[ShardStats, list[str]]],
) -> None:
    _init_worker(_InlineProgress(bar))
    try:
        for p, name in todo:
            results.append(_process_file(p, name, settings))
            bar.update(1)
    finally:
        _init_worker(None)


def _build_in_pool(
    todo: list[tuple[Path, str]],
    settings: _ShardSettings,
    workers: int,
    bar: Any,
    results: list[tuple[ShardStats, list[str]]],
) -> None:
    ctx = mp.get_context()
    # A plain queue handed to the workers as they start: no Manager server process that would
    # outlive a killed run; the workers themselves die with this process (_die_with_parent).
    progress_q = ctx.Queue()
    with ctx.Pool(min(workers, len(todo)), _init_worker, (progress_q,)) as pool:
        pending = [pool.apply_async(_process_file, (p, name, settings)) for p, name in todo]
        scenarios = 0
        while pending:
            try:
                scenarios += progress_q.get(timeout=0.2)
                while True:
                    scenarios += progress_q.get_nowait()
            except queue.Empty:
                pass
            for job in [j for j in pending if j.ready()]:
                results.append(job.get())
                pending.remove(job)
                bar.update(1)
            bar.set_postfix(scenarios=scenarios, samples=sum(x.samples for x, _ in results))
    progress_q.close()


def preprocess(
    data: str | Path | list[str | Path],
    cache_dir: str | Path,
    config: FeatureConfig | None = None,
    *,
    split: str = "training",
    all_agents: bool = False,
    workers: int = 1,
    num_shards: int = 1,
    shard_index: int = 0,
    progress: bool = True,
    skip_corrupt: bool = False,
    verify: bool = True,
) -> PreprocessSummary:
    """Preprocess scenario files into a cache (see :mod:`golfer.data.cache`).

    A rerun skips input files whose shard is complete and intact (``verify``: sizes, checksums
    and finite values of every array, :func:`~golfer.data.cache.verify_shard`); a damaged shard,
    or the shard of an input file whose content changed, is rebuilt. The cache's settings must
    match. Several runs (machines, or processes) may write into one cache at once: each removes
    only its own temporaries and those of dead processes of its host.

    Raises:
        ConfigError: bad arguments (split, shard index, workers).
        DataError: no input files, a cache built with other settings or another format
            version, a scenario whose samples cannot be built (naming file and record), no
            scenario read from any input, and (without ``skip_corrupt``) a corrupt record or
            an invalid scenario, naming file and record. With ``skip_corrupt`` those are
            skipped, counted and listed in :attr:`PreprocessSummary.corrupt_records`.
    """
    from golfer.io import expand_paths

    config = config if config is not None else FeatureConfig()
    _check_arguments(split, all_agents, workers, num_shards, shard_index)
    start = time.perf_counter()
    cache = Path(cache_dir)
    paths = expand_paths(data)[shard_index::num_shards]
    open_cache_for_writing(cache, CacheMeta(config, all_agents=all_agents, split=split))
    names = [shard_name(p) for p in paths]
    if len(set(names)) != len(names):
        raise DataError("two input files have the same name and content; remove one")
    summary = PreprocessSummary(cache_dir=str(cache), input_files=len(paths))
    remove_stale_shard_temporaries(cache)
    todo = _shards_to_build(cache, paths, names, summary, verify)
    settings = _ShardSettings(cache, config, all_agents=all_agents, skip_corrupt=skip_corrupt)
    results = _build_shards(todo, settings, workers, progress)
    _count_results(summary, results)
    _count_cache(summary, cache)
    summary.seconds = time.perf_counter() - start
    if paths and summary.scenarios == 0 and summary.shards_resumed == 0:
        skipped = summary.corrupt_records
        detail = f"; {len(skipped)} corrupt records skipped, first: {skipped[0]}" if skipped else ""
        raise DataError(f"no scenario could be read from the {len(paths)} input file(s){detail}")
    return summary


def _check_arguments(
    split: str, all_agents: bool, workers: int, num_shards: int, shard_index: int
) -> None:
    """ConfigError for the arguments of :func:`preprocess` that cannot work together."""
    check_split(split)
    if all_agents and split != "training":
        raise ConfigError("all_agents is for the training split only")
    if workers < 1:
        raise ConfigError(f"workers must be >= 1, got {workers}")
    if num_shards < 1 or not 0 <= shard_index < num_shards:
        raise ConfigError(f"shard_index must be in [0, {num_shards}), got {shard_index}")


def _build_shards(
    todo: list[tuple[Path, str]], settings: _ShardSettings, workers: int, progress: bool
) -> list[tuple[ShardStats, list[str]]]:
    """Build the shards of ``todo`` (in this process, or a pool of ``workers``), with a bar."""
    from golfer.progress import Progress

    bar: Progress[Any] = Progress(
        total=len(todo), unit="shard", desc="preprocess", enabled=progress
    )
    results: list[tuple[ShardStats, list[str]]] = []
    try:
        if workers == 1 or len(todo) <= 1:
            _build_inline(todo, settings, bar, results)
        else:
            _build_in_pool(todo, settings, workers, bar, results)
    finally:
        bar.close()
    return results


def _count_results(summary: PreprocessSummary, results: list[tuple[ShardStats, list[str]]]) -> None:
    """Add the shards written by this run (and their corrupt records) to ``summary``."""
    for r, messages in results:
        summary.corrupt_records.extend(messages)
        summary.shards_written += 1
        summary.scenarios += r.scenarios
        summary.samples += r.samples
        summary.skipped.update(r.skipped)
        summary.source_bytes += r.source_bytes


def _count_cache(summary: PreprocessSummary, cache: Path) -> None:
    """Add the samples and bytes of every finished shard of the cache (any run's)."""
    for d in finished_shards(cache):
        meta = read_shard_meta(d)
        if meta is not None:
            summary.total_samples += int(meta["samples"])
            summary.total_bytes_on_disk += sum(f.stat().st_size for f in d.iterdir())


def _shards_to_build(
    cache: Path, paths: list[Path], names: list[str], summary: PreprocessSummary, verify: bool
) -> list[tuple[Path, str]]:
    """The inputs whose shard is missing, damaged or outdated; counts the others as resumed."""
    finished = {d.name: d for d in finished_shards(cache)}
    todo: list[tuple[Path, str]] = []
    for p, name in zip(paths, names):
        # Shards of an earlier content of this input (same file name, other fingerprint).
        stem = _stem(p)
        for old, d in finished.items():
            if old != name and old.rpartition("-")[0] == stem and _source_name(d) == p.name:
                log.warning("%s changed since its shard %s was written; rebuilding", p, old)
                shutil.rmtree(d, ignore_errors=True)
                summary.shards_rebuilt += 1
        if name in finished:
            problem = verify_shard(finished[name]) if verify else None
            if problem is None:
                summary.shards_resumed += 1
                continue
            log.warning("shard %s of %s is damaged (%s); rebuilding", name, p, problem)
            shutil.rmtree(finished[name], ignore_errors=True)
            summary.shards_rebuilt += 1
        todo.append((p, name))
    return todo


def _source_name(shard_dir: Path) -> str | None:
    try:
        meta = read_shard_meta(shard_dir)
    except DataError:
        return None
    return None if meta is None else Path(str(meta.get("source", ""))).name
