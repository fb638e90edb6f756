"""collate: padding with masks, context one-hots; on-the-fly batches from scenarios."""

from __future__ import annotations

import dataclasses
from collections import Counter

import numpy as np
import pytest
import torch

from golfer.constants import LaneType, MapFeatureKind, ObjectType, SignalState
from golfer.data import FeatureConfig, build_samples, collate, iter_scenario_batches
from golfer.data.sample import SKIP_NO_TARGETS
from golfer.data.tokens import (
    AGENT_CTX_IS_SDC,
    AGENT_CTX_IS_TARGET,
    AGENT_CTX_TYPE,
    ROAD_CTX_HAS_SIGNAL,
    ROAD_CTX_KIND,
    ROAD_CTX_LANE_TYPE,
    ROAD_CTX_LINE_TYPE,
    ROAD_CTX_SIGNAL,
    ROAD_CTX_SPEED_LIMIT,
)
from golfer.errors import DataError
from golfer.scenario import Scenario

CONFIG = FeatureConfig()


def test_collate_pads_to_batch_max_with_masks(scenario: Scenario) -> None:
    a = build_samples(scenario, CONFIG).samples
    small = build_samples(scenario, dataclasses.replace(CONFIG, max_agents=2, max_polylines=3))
    samples = [a[0], small.samples[1]]
    batch = collate(samples)
    assert batch.agent_tokens.shape == (2, 4, 11, 11)
    assert batch.road_tokens.shape == (2, a[0].num_polylines, 20, 4)
    assert batch.agent_mask.tolist() == [[True] * 4, [True, True, False, False]]
    assert batch.road_mask[1].sum() == 3
    assert (batch.agent_tokens[1, 2:] == 0).all() and not batch.agent_token_mask[1, 2:].any()
    assert (batch.agent_context[1, 2:] == 0).all() and (batch.road_context[1, 3:] == 0).all()
    assert batch.origin_xy.dtype == torch.float64 and batch.heading.dtype == torch.float64
    assert batch.scenario_ids == ("handmade", "handmade")
    assert batch.track_ids.tolist() == [100, 101]
    fixed = collate(samples, num_agents=64, num_polylines=256)
    assert fixed.agent_tokens.shape[1] == 64 and fixed.road_tokens.shape[1] == 256
    with pytest.raises(DataError, match="fixed sizes"):
        collate(samples, num_agents=3)
    with pytest.raises(DataError, match="no samples"):
        collate([])


def test_context_one_hots(scenario: Scenario) -> None:
    batch = collate(build_samples(scenario, CONFIG).samples[:1])
    ctx = batch.agent_context[0]
    assert ctx[0, AGENT_CTX_IS_TARGET] == 1 and ctx[1:, AGENT_CTX_IS_TARGET].sum() == 0
    assert ctx[:, AGENT_CTX_IS_SDC].tolist() == [0, 1, 0, 0]
    assert (ctx[:, AGENT_CTX_TYPE].sum(dim=1) == 1).all()
    assert ctx[0, AGENT_CTX_TYPE].argmax() == ObjectType.VEHICLE
    road = batch.road_context[0]
    kinds = road[:, ROAD_CTX_KIND].argmax(dim=1)
    lane = kinds == MapFeatureKind.LANE
    assert (road[lane][:, ROAD_CTX_LANE_TYPE].argmax(dim=1) == LaneType.SURFACE_STREET).all()
    assert road[~lane][:, ROAD_CTX_LANE_TYPE].sum() == 0
    assert road[:, ROAD_CTX_LINE_TYPE].sum() == 0  # no road lines in the scene
    np.testing.assert_allclose(road[lane][:, ROAD_CTX_SPEED_LIMIT], 30 * 0.44704 / 30, rtol=1e-6)
    # Lane 7 (through the target) has a green light; lane 8 none.
    signal = road[:, ROAD_CTX_HAS_SIGNAL] == 1
    assert signal.any() and (signal & ~lane).sum() == 0
    assert (road[signal][:, ROAD_CTX_SIGNAL].argmax(dim=1) == SignalState.GO).all()
    assert road[~signal][:, ROAD_CTX_SIGNAL].sum() == 0


def test_iter_scenario_batches_covers_every_target(scenario: Scenario) -> None:
    empty = dataclasses.replace(
        scenario,
        tracks_to_predict=np.zeros(0, np.int64),
        tracks_to_predict_difficulty=np.zeros(0, np.int8),
    )
    skipped: Counter[str] = Counter()
    batches = list(iter_scenario_batches([scenario, empty, scenario], CONFIG, 3, skipped=skipped))
    assert [b.batch_size for b in batches] == [3, 1]
    ids = [t for b in batches for t in b.track_ids.tolist()]
    assert ids == [100, 101, 100, 101]
    assert skipped == {SKIP_NO_TARGETS: 1}


def test_batch_pin_memory_roundtrip(scenario: Scenario) -> None:
    batch = collate(build_samples(scenario, CONFIG).samples)
    moved = batch.to("cpu")
    assert torch.equal(moved.road_tokens, batch.road_tokens)
