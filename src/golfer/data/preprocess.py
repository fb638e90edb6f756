"""Scenario files to a sample cache: one shard per input file, parallel, resumable.

``num_shards``/``shard_index`` split the input files between machines (Slurm arrays, Kubernetes
jobs): machine ``i`` takes the files ``j`` with ``j % num_shards == i``; all may write into the
same cache directory. ``workers`` processes share one machine's files.
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import queue
import shutil
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from golfer.config import check_split
from golfer.data.cache import (
    SHARD_META,
    SHARDS_DIR,
    CacheMeta,
    ShardStats,
    ShardWriter,
    finished_shards,
    open_cache_for_writing,
    read_shard_meta,
)
from golfer.data.config import FeatureConfig
from golfer.data.features import build_samples
from golfer.data.sample import SKIP_CORRUPT_RECORD
from golfer.errors import ConfigError, DataError


@dataclass
class PreprocessSummary:
    """What a preprocess run did; ``total_*`` count the whole cache (earlier runs too)."""

    cache_dir: str
    input_files: int
    shards_written: int = 0
    shards_resumed: int = 0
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
                f"(of {self.input_files} input files for this machine)",
                f"scenarios: {self.scenarios} ({rate:.1f}/s)",
                f"samples:   {self.samples}",
                f"skipped:   {skipped}",
                f"time:      {self.seconds:.1f} s",
                f"on disk:   {self.total_bytes_on_disk / 1e6:.1f} MB for {self.total_samples} samples "
                f"in the whole cache",
            ]
        )


def shard_name(path: Path) -> str:
    """A stable shard name for an input file: its name and size, not its directory."""
    size = path.stat().st_size
    digest = hashlib.sha1(f"{path.name}:{size}".encode()).hexdigest()[:10]
    stem = path.name.replace(".", "_")[:80]
    return f"{stem}-{digest}"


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


def _process_file(
    path: Path, cache_dir: Path, name: str, config: FeatureConfig, all_agents: bool
) -> ShardStats:
    """Build and write one shard (runs in a worker process or inline)."""
    from golfer.io import ReadStats, iter_scenario_records

    start = time.perf_counter()
    stats = ShardStats(name=name, source=str(path), source_bytes=path.stat().st_size)
    writer = ShardWriter(cache_dir, name)
    read_stats = ReadStats()
    try:
        # Corrupt records and records that are no consistent Scenario are skipped (and logged)
        # by the reader; both count as SKIP_CORRUPT_RECORD below.
        for _, index, scenario in iter_scenario_records(path, skip_corrupt=True, stats=read_stats):
            try:
                result = build_samples(scenario, config, all_agents=all_agents)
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
    return writer.commit(stats)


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
) -> PreprocessSummary:
    """Preprocess scenario files into a cache (see :mod:`golfer.data.cache`).

    A rerun skips input files whose shard is complete; the cache's settings must match.

    Raises:
        ConfigError: bad arguments (split, shard index, workers).
        DataError: no input files, a cache built with other settings or another format
            version, or a scenario whose samples cannot be built (naming file and record).
            Corrupt records are skipped and counted, not raised.
    """
    from golfer.io import expand_paths

    config = config if config is not None else FeatureConfig()
    check_split(split)
    if all_agents and split != "training":
        raise ConfigError("all_agents is for the training split only")
    if workers < 1:
        raise ConfigError(f"workers must be >= 1, got {workers}")
    if num_shards < 1 or not 0 <= shard_index < num_shards:
        raise ConfigError(f"shard_index must be in [0, {num_shards}), got {shard_index}")
    start = time.perf_counter()
    cache = Path(cache_dir)
    paths = expand_paths(data)[shard_index::num_shards]
    open_cache_for_writing(cache, CacheMeta(config, all_agents=all_agents, split=split))
    names = [shard_name(p) for p in paths]
    if len(set(names)) != len(names):
        raise DataError("two input files have the same name and size; rename one")
    summary = PreprocessSummary(cache_dir=str(cache), input_files=len(paths))
    todo: list[tuple[Path, str]] = []
    for p, name in zip(paths, names):
        if (cache / SHARDS_DIR / name / SHARD_META).exists():
            summary.shards_resumed += 1
        else:
            for stale in (cache / SHARDS_DIR).glob(f".tmp-{name}-*"):
                shutil.rmtree(stale, ignore_errors=True)  # left by a killed run of this shard
            todo.append((p, name))

    from golfer.progress import Progress

    bar: Progress[Any] = Progress(
        total=len(todo), unit="shard", desc="preprocess", enabled=progress
    )
    results: list[ShardStats] = []
    try:
        if workers == 1 or len(todo) <= 1:
            inline = _InlineProgress(bar)
            _init_worker(inline)
            try:
                for p, name in todo:
                    results.append(_process_file(p, cache, name, config, all_agents))
                    bar.update(1)
            finally:
                _init_worker(None)
        else:
            ctx = mp.get_context()
            with ctx.Manager() as manager:
                progress_q = manager.Queue()
                with ctx.Pool(min(workers, len(todo)), _init_worker, (progress_q,)) as pool:
                    pending = [
                        pool.apply_async(_process_file, (p, cache, name, config, all_agents))
                        for p, name in todo
                    ]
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
                        bar.set_postfix(
                            scenarios=scenarios, samples=sum(x.samples for x in results)
                        )
    finally:
        bar.close()
    for r in results:
        summary.shards_written += 1
        summary.scenarios += r.scenarios
        summary.samples += r.samples
        summary.skipped.update(r.skipped)
        summary.source_bytes += r.source_bytes
    for d in finished_shards(cache):
        meta = read_shard_meta(d)
        if meta is not None:
            summary.total_samples += int(meta["samples"])
            summary.total_bytes_on_disk += sum(f.stat().st_size for f in d.iterdir())
    summary.seconds = time.perf_counter() - start
    return summary
