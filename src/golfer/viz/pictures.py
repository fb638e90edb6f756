"""Picture files of many scenarios: a PNG each (:mod:`golfer.viz`), a GIF on request
(:mod:`golfer.viz.animation`), named after the scenario id (``golfer viz``, the demo)."""

from __future__ import annotations

import logging
from collections.abc import Iterable, Sequence
from pathlib import Path

from golfer.errors import DataError
from golfer.predictions import Predictions
from golfer.scenario import Scenario
from golfer.viz.animation import save_gif
from golfer.viz.draw import DEFAULT_CONFIG, VizConfig, _require, save_png

log = logging.getLogger(__name__)


def safe_name(scenario_id: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in scenario_id) or "scenario"


def render_scenarios(
    scenarios: Iterable[Scenario],
    out_dir: str | Path,
    predictions: Predictions | None = None,
    *,
    scenario_ids: Sequence[str] | None = None,
    max_scenarios: int | None = None,
    gif: bool = False,
    config: VizConfig = DEFAULT_CONFIG,
    progress: bool = False,
) -> list[Path]:
    """A PNG (and optionally a GIF) per scenario in ``out_dir``; returns the written paths.

    Raises:
        DataError: ``scenario_ids`` were asked for and some are not in the data.
    """
    _require()
    from golfer.progress import Progress

    out = Path(out_dir)
    wanted = set(scenario_ids) if scenario_ids else None
    found: set[str] = set()
    written: list[Path] = []
    bar: Progress[None] = Progress(
        total=max_scenarios, desc="viz", unit="scenario", enabled=progress
    )
    for sc in scenarios:
        if wanted is not None and sc.scenario_id not in wanted:
            continue
        if max_scenarios is not None and len(found) >= max_scenarios:
            break
        found.add(sc.scenario_id)
        name = safe_name(sc.scenario_id)
        written.append(save_png(sc, out / f"{name}.png", predictions, config=config))
        if gif:
            written.append(save_gif(sc, out / f"{name}.gif", predictions, config=config))
        bar.update(1)
        if wanted is not None and found >= wanted:
            break
    bar.close()
    if wanted is not None and wanted - found:
        raise DataError(f"scenarios not found in the data: {sorted(wanted - found)}")
    if predictions is not None and found and not found & set(predictions.scenario_ids.tolist()):
        log.warning(
            "the predictions hold none of the %d drawn scenario(s) (e.g. %s): drawn without "
            "predictions (predictions of another file or split?)",
            len(found),
            sorted(found)[0],
        )
    return written
