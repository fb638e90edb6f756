"""Which share of the records the calling process reads: DDP rank x DataLoader worker."""

from __future__ import annotations

import sys

from golfer.errors import DataError


def current_shard(rank: int | None = None, world_size: int | None = None) -> tuple[int, int]:
    """``(shard_index, num_shards)`` for the calling process.

    Combines the distributed rank (``rank``/``world_size``, else ``torch.distributed`` when it is
    initialised, else a single process) with the DataLoader worker of the current process, so
    that every (machine, worker) pair reads a disjoint share of the records. Pass the result to
    ``read_scenarios(..., shard_index=, num_shards=)``. torch is only consulted when the caller
    has already imported it.
    """
    worker_id, num_workers = 0, 1
    torch = sys.modules.get("torch")
    if torch is not None:
        info = torch.utils.data.get_worker_info()
        if info is not None:
            worker_id, num_workers = int(info.id), int(info.num_workers)
        dist = torch.distributed
        if rank is None and dist.is_available() and dist.is_initialized():
            rank, world_size = int(dist.get_rank()), int(dist.get_world_size())
    rank = 0 if rank is None else rank
    world_size = 1 if world_size is None else world_size
    if not 0 <= rank < world_size:
        raise DataError(f"rank {rank} outside [0, {world_size})")
    return rank * num_workers + worker_id, world_size * num_workers
