"""Features of the real WOMD scenarios in ../shared/womd (facts from its README)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from golfer.constants import MapFeatureKind
from golfer.data import FeatureConfig, build_samples, collate, preprocess
from golfer.data.dataset import CacheDataset
from golfer.data.tokens import AGENT_COS_HEADING, AGENT_SIN_HEADING, AGENT_X, AGENT_Y
from golfer.geometry import agent_to_world
from golfer.io import read_scenarios

CONFIG = FeatureConfig()


def test_one_scenario_targets_frames_and_futures(one_scenario_path: Path) -> None:
    scenario = next(read_scenarios(one_scenario_path))
    result = build_samples(scenario, CONFIG)
    assert not result.skipped
    assert [s.track_id for s in result.samples] == [2320, 1676, 1675]
    for s in result.samples:
        i = scenario.track_index(s.track_id)
        np.testing.assert_allclose(
            s.origin_xy, [scenario.tracks.x[i, 10], scenario.tracks.y[i, 10]]
        )
        np.testing.assert_allclose(s.agent_tokens[0, -1, [AGENT_X, AGENT_Y]], 0.0, atol=1e-4)
        np.testing.assert_allclose(
            s.agent_tokens[0, -1, [AGENT_SIN_HEADING, AGENT_COS_HEADING]], [0.0, 1.0], atol=1e-5
        )
        assert s.agent_is_sdc.sum() == 1  # the SDC (track 82) is always in
        assert s.num_polylines == CONFIG.max_polylines
        # Futures map back to the world frame exactly where the track is valid.
        world = agent_to_world(
            s.future_xy[None].astype(np.float64), s.origin_xy[None], np.array([s.heading])
        )[0]
        valid = scenario.tracks.valid[i, 11:91]
        np.testing.assert_array_equal(s.future_mask, valid)
        np.testing.assert_allclose(world[valid, 0], scenario.tracks.x[i, 11:91][valid], atol=1e-3)
        # Only states valid in the scenario are valid tokens.
        assert s.agent_token_mask.sum() <= scenario.tracks.valid[:, :11].sum()
    # Vehicle 1676 is invalid at steps 16-18, 30, 76, 77 and 86-90: 69 valid future steps.
    assert result.samples[1].future_mask.sum() == 69
    batch = collate(result.samples)
    assert batch.road_context[..., -3].sum() > 0  # lanes with signal states at the current step
    assert (
        np.isfinite(batch.agent_tokens.numpy()).all()
        and np.isfinite(batch.road_tokens.numpy()).all()
    )
    kinds = {int(k) for s in result.samples for k in s.road_kinds}
    assert {MapFeatureKind.LANE, MapFeatureKind.ROAD_LINE, MapFeatureKind.ROAD_EDGE} <= kinds


def test_real_cache_is_small_and_fp16_is_close(
    tmp_path: Path, one_scenario_path: Path, scenario_input_path: Path
) -> None:
    summary = preprocess([one_scenario_path, scenario_input_path], tmp_path / "c", progress=False)
    assert (summary.scenarios, summary.samples) == (2, 7)
    raw = one_scenario_path.stat().st_size + scenario_input_path.stat().st_size
    assert summary.total_bytes_on_disk < 0.5 * raw
    ds = CacheDataset(tmp_path / "c", CONFIG)
    fresh = {
        (s.scenario_id, s.track_id): s
        for p in (one_scenario_path, scenario_input_path)
        for s in build_samples(next(read_scenarios(p)), CONFIG).samples
    }
    for i in range(len(ds)):
        got = ds[i]
        want = fresh[(got.scenario_id, got.track_id)]
        # Coordinates stay within ~130 m of the target, where fp16 rounds to <= 6.3 cm.
        assert np.abs(want.road_tokens).max() < 130.0
        np.testing.assert_allclose(got.road_tokens, want.road_tokens, atol=0.0625)
        np.testing.assert_allclose(got.agent_tokens, want.agent_tokens, atol=0.0625)


def test_all_agents_on_a_real_scenario(scenario_input_path: Path) -> None:
    scenario = next(read_scenarios(scenario_input_path))
    result = build_samples(scenario, CONFIG, all_agents=True)
    ids = [s.track_id for s in result.samples]
    assert ids[:4] == [625, 2694, 2677, 635] and len(ids) == len(set(ids)) > 4
    assert all(s.future_mask.sum() >= CONFIG.min_future_steps for s in result.samples[4:])
