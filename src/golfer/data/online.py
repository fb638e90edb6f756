"""Batches built on the fly from scenarios (inference, validation), without a cache."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Iterator

from golfer.data.batch import Batch
from golfer.data.collate import collate
from golfer.data.config import FeatureConfig
from golfer.data.features import build_samples
from golfer.data.sample import Sample
from golfer.errors import ConfigError
from golfer.scenario import Scenario


def iter_scenario_samples(
    scenarios: Iterable[Scenario],
    config: FeatureConfig,
    *,
    all_agents: bool = False,
    skipped: Counter[str] | None = None,
) -> Iterator[Sample]:
    """Samples of each scenario's targets, in scenario then target order.

    Skipped items are added to ``skipped`` (by reason) when given.
    """
    for scenario in scenarios:
        result = build_samples(scenario, config, all_agents=all_agents)
        if skipped is not None:
            skipped.update(result.skipped)
        yield from result.samples


def iter_scenario_batches(
    scenarios: Iterable[Scenario],
    config: FeatureConfig,
    batch_size: int,
    *,
    all_agents: bool = False,
    skipped: Counter[str] | None = None,
) -> Iterator[Batch]:
    """:class:`Batch` es of at most ``batch_size`` samples (the last may be smaller).

    Batches may mix targets of several scenarios; ``batch.scenario_ids`` and ``batch.track_ids``
    say whose each row is. Skips are counted into ``skipped`` when given.
    """
    if batch_size < 1:
        raise ConfigError(f"batch_size must be >= 1, got {batch_size}")
    pending: list[Sample] = []
    for sample in iter_scenario_samples(scenarios, config, all_agents=all_agents, skipped=skipped):
        pending.append(sample)
        if len(pending) == batch_size:
            yield collate(pending)
            pending = []
    if pending:
        yield collate(pending)
