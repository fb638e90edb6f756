"""Gathering accumulators across ``torch.distributed`` ranks (torch is imported only here).

Every rank sends its accumulator state (plain numpy arrays) to every other rank; each merges them
in rank order, so all ranks end with the same accumulator. Because mAP pools samples before
computing AP, the merged result equals a single-process evaluation of all the data.
"""

from __future__ import annotations

from typing import Any

from golfer.errors import MissingDependencyError
from golfer.metrics.accumulator import MotionMetricsAccumulator


def all_gather_accumulator(
    accumulator: MotionMetricsAccumulator, group: Any = None
) -> MotionMetricsAccumulator:
    """A new accumulator holding the data of all ranks of ``group`` (default: the world).

    Without an initialised process group (or with one rank) it returns a copy of
    ``accumulator``. Collective: every rank of the group must call it.
    """
    state = accumulator.state_dict()
    try:
        import torch.distributed as dist
    except ImportError:  # pragma: no cover - torch is a dependency of golfer
        raise MissingDependencyError(
            "all_gather_accumulator needs torch: pip install torch"
        ) from None
    if not (dist.is_available() and dist.is_initialized()) or dist.get_world_size(group) == 1:
        return MotionMetricsAccumulator.from_state_dict(state, accumulator.config)
    states: list[Any] = [None] * dist.get_world_size(group)
    dist.all_gather_object(states, state, group=group)
    merged = MotionMetricsAccumulator(accumulator.config)
    for rank_state in states:
        merged.merge(MotionMetricsAccumulator.from_state_dict(rank_state, accumulator.config))
    return merged
