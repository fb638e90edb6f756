"""Samples to a padded :class:`~golfer.data.batch.Batch`, expanding context codes to one-hots.

Legend: B batch, A agent slots, P polyline slots, V points, T steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch

from golfer.constants import NUM_FUTURE_STEPS
from golfer.data.batch import Batch
from golfer.data.sample import Sample
from golfer.data.tokens import NO_SIGNAL, agent_context, road_context
from golfer.errors import DataError


def collate(
    samples: Sequence[Sample],
    *,
    num_agents: int | None = None,
    num_polylines: int | None = None,
) -> Batch:
    """Pad ``samples`` into a :class:`Batch`.

    Agents and polylines are padded to the batch maximum (at least one polyline slot, so an
    all-empty roadgraph still gives a well-formed batch), or to ``num_agents`` /
    ``num_polylines`` when given (fixed shapes, e.g. for compiled models); samples with more
    are an error.
    """
    if not samples:
        raise DataError("collate: no samples")
    b = len(samples)
    a_max = max(s.num_agents for s in samples)
    p_max = max(1, max(s.num_polylines for s in samples))
    a_n = a_max if num_agents is None else num_agents
    p_n = p_max if num_polylines is None else num_polylines
    if a_n < a_max or p_n < p_max:
        raise DataError(
            f"collate: samples need {a_max} agents and {p_max} polylines, "
            f"fixed sizes are {a_n} and {p_n}"
        )
    agents = _pad_agents(samples, a_n)
    roads = _pad_roads(samples, p_n)
    future_xy = np.zeros((b, NUM_FUTURE_STEPS, 2), np.float32)
    future_mask = np.zeros((b, NUM_FUTURE_STEPS), bool)
    origin = np.zeros((b, 2), np.float64)
    heading = np.zeros(b, np.float64)
    track_ids = np.zeros(b, np.int64)
    object_types = np.zeros(b, np.int64)
    for i, s in enumerate(samples):  # per sample: slice copies only
        future_xy[i] = s.future_xy
        future_mask[i] = s.future_mask
        origin[i] = s.origin_xy
        heading[i] = s.heading
        track_ids[i] = s.track_id
        object_types[i] = s.object_type
    tensors = {name: torch.from_numpy(a) for name, a in {**agents, **roads}.items()}
    return Batch(
        **tensors,
        target_future_xy=torch.from_numpy(future_xy),
        target_future_mask=torch.from_numpy(future_mask),
        origin_xy=torch.from_numpy(origin),
        heading=torch.from_numpy(heading),
        track_ids=torch.from_numpy(track_ids),
        object_types=torch.from_numpy(object_types),
        scenario_ids=tuple(s.scenario_id for s in samples),
    )


def _padded(rows: Sequence[np.ndarray], n: int, dtype: Any, fill: Any = 0) -> np.ndarray:
    """(B, n, ...) of per-sample (k_i, ...) rows, padded with ``fill`` after each sample's k_i."""
    out = np.full((len(rows), n, *rows[0].shape[1:]), fill, dtype)
    for i, row in enumerate(rows):  # slice copies only
        out[i, : len(row)] = row
    return out


def _pad_agents(samples: Sequence[Sample], a_n: int) -> dict[str, np.ndarray]:
    """The agent fields of a :class:`Batch`, padded to ``a_n`` agents (numpy)."""
    types = _padded([s.agent_object_types for s in samples], a_n, np.int8)
    is_sdc = _padded([s.agent_is_sdc for s in samples], a_n, bool)
    mask = _padded([np.ones(s.num_agents, bool) for s in samples], a_n, bool)
    return {
        "agent_tokens": _padded([s.agent_tokens for s in samples], a_n, np.float32),
        "agent_token_mask": _padded([s.agent_token_mask for s in samples], a_n, bool),
        "agent_context": agent_context(types, is_sdc, mask),
        "agent_mask": mask,
    }


def _pad_roads(samples: Sequence[Sample], p_n: int) -> dict[str, np.ndarray]:
    """The road fields of a :class:`Batch`, padded to ``p_n`` polylines (numpy)."""
    mask = _padded([np.ones(s.num_polylines, bool) for s in samples], p_n, bool)
    context = road_context(
        _padded([s.road_kinds for s in samples], p_n, np.int8),
        _padded([s.road_types for s in samples], p_n, np.int8),
        _padded([s.road_signal_states for s in samples], p_n, np.int8, NO_SIGNAL),
        _padded([s.road_speed_limit_mps for s in samples], p_n, np.float32),
        mask,
    )
    return {
        "road_tokens": _padded([s.road_tokens for s in samples], p_n, np.float32),
        "road_token_mask": _padded([s.road_token_mask for s in samples], p_n, bool),
        "road_context": context,
        "road_mask": mask,
    }
