"""The web viewer: one self-contained HTML file of scenarios and predictions (``golfer view``).

The file holds its script, style and data (no server, no network): the map (lanes, road lines and
edges, crosswalks, speed bumps, driveways, stop signs), traffic-signal states per step, every
agent's box, heading and speed per step, the targets' ground truth, and for each predictions file
the K modes of each target with their probabilities and the target's minADE/minFDE. The page
draws one canvas (map layers cached as ``Path2D`` objects in world coordinates, so a frame is a
few strokes however many map points there are) with a time slider, play/pause, zoom and pan, a
searchable scenario list, toggles per layer, target and predictions file, and hover details.

Large arrays travel as base64 little-endian float32/int8 relative to a per-scenario origin, which
keeps a 20k-point map at about 100 kB and parses without JSON number conversion.

Legend: A agents, T steps, K modes, N map points, S signal slots.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Iterable, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from golfer.atomic import atomic_write_text
from golfer.constants import (
    NUM_FUTURE_STEPS,
    MapFeatureKind,
    ObjectType,
    RoadEdgeType,
    SignalState,
)
from golfer.errors import DataError
from golfer.metrics import CHALLENGE_CONFIG, TargetMetrics, evaluate_predictions
from golfer.predictions import Predictions
from golfer.scenario import Scenario
from golfer.viz.draw import _BROKEN, _YELLOW, TARGET_HUES

MAP_STYLES = (
    "lane",
    "lane_junction",
    "line_white",
    "line_white_broken",
    "line_yellow",
    "line_yellow_broken",
    "road_edge",
    "median",
    "crosswalk",
    "speed_bump",
    "driveway",
    "stop_sign",
)
"""Style code of each map feature (index into this tuple), drawn by the page."""


def _b64(array: np.ndarray, dtype: Any) -> str:
    return base64.b64encode(
        np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()
    ).decode()


def map_styles(scenario: Scenario) -> np.ndarray:
    """(F,) int8 style code (:data:`MAP_STYLES`) of each map feature."""
    m = scenario.map
    style = np.zeros(m.num_features, np.int8)
    kinds, types = m.kinds, m.types
    style[(kinds == MapFeatureKind.LANE) & m.interpolating] = 1
    yellow = np.isin(types, [int(t) for t in _YELLOW])
    broken = np.isin(types, [int(t) for t in _BROKEN])
    line = kinds == MapFeatureKind.ROAD_LINE
    style[line] = (2 + 2 * yellow + broken)[line]
    edge = kinds == MapFeatureKind.ROAD_EDGE
    style[edge] = np.where(types[edge] == RoadEdgeType.MEDIAN, 7, 6)
    for kind, code in (
        (MapFeatureKind.CROSSWALK, 8),
        (MapFeatureKind.SPEED_BUMP, 9),
        (MapFeatureKind.DRIVEWAY, 10),
        (MapFeatureKind.STOP_SIGN, 11),
    ):
        style[kinds == kind] = code
    return style


def _map_payload(scenario: Scenario, origin: np.ndarray) -> dict[str, Any]:
    m = scenario.map
    points = m.points_xyz
    features = np.stack([map_styles(scenario), points.offsets[:-1], points.lengths()], -1)
    return {
        "points": _b64(points.values[:, :2] - origin, np.float32),
        "features": _b64(features, np.int32),
        "num_features": int(m.num_features),
    }


def _signal_payload(scenario: Scenario, origin: np.ndarray) -> dict[str, Any]:
    sig = scenario.signals
    s = int(sig.valid.shape[1]) if sig.num_steps else 0
    states = np.where(sig.valid, sig.states, -1).astype(np.int8)
    return {
        "slots": s,
        "xy": _b64(sig.stop_points_xyz[..., :2] - origin, np.float32) if s else "",
        "states": _b64(states, np.int8) if s else "",
        "lane_ids": sig.lane_ids[0].tolist() if s else [],
    }


def _agent_payload(scenario: Scenario, origin: np.ndarray) -> dict[str, Any]:
    tr = scenario.tracks
    valid = tr.valid
    # One box size per agent: the median of its valid states (sizes jitter between steps).
    length = np.array(
        [np.median(tr.length[i, valid[i]]) if valid[i].any() else 0.0 for i in range(tr.num_tracks)]
    )
    width = np.array(
        [np.median(tr.width[i, valid[i]]) if valid[i].any() else 0.0 for i in range(tr.num_tracks)]
    )
    speed = np.hypot(tr.velocity_x, tr.velocity_y)
    return {
        "count": tr.num_tracks,
        "ids": tr.ids.tolist(),
        "types": tr.object_types.astype(int).tolist(),
        "x": _b64(np.where(valid, tr.x - origin[0], 0.0), np.float32),
        "y": _b64(np.where(valid, tr.y - origin[1], 0.0), np.float32),
        "heading": _b64(np.where(valid, tr.heading, 0.0), np.float32),
        "speed": _b64(np.where(valid, speed, 0.0), np.float32),
        "valid": _b64(valid, np.uint8),
        "length": np.round(length, 2).tolist(),
        "width": np.round(width, 2).tolist(),
    }


def _prediction_payload(
    scenario: Scenario,
    predictions: Predictions,
    targets: TargetMetrics | None,
    origin: np.ndarray,
) -> list[dict[str, Any]]:
    """The modes (most likely first) and metrics of each predicted target of the scenario."""
    own = predictions.select(predictions.scenario_ids == scenario.scenario_id)
    index = {int(t): i for i, t in enumerate(scenario.tracks.ids.tolist())}
    rows = {}
    if targets is not None:
        mine = np.flatnonzero(targets.scenario_ids == scenario.scenario_id)
        rows = {int(targets.track_ids[r]): int(r) for r in mine}
    out = []
    for n in range(own.num_targets):
        tid = int(own.track_ids[n])
        if tid not in index:
            continue
        p = own.scores[n].astype(np.float64)
        p = p / p.sum() if p.sum() > 0 else np.full_like(p, 1.0 / len(p))
        order = np.argsort(-p, kind="stable")
        entry: dict[str, Any] = {
            "track": tid,
            "agent": index[tid],
            "modes": len(order),
            "xy": _b64(own.trajectories_xy[n, order] - origin, np.float32),
            "prob": np.round(p[order], 4).tolist(),
        }
        if tid in rows and targets is not None:
            r = rows[tid]
            entry["min_ade"] = _nan_to_none(targets.min_ade[r])
            entry["min_fde"] = _nan_to_none(targets.min_fde[r])
            entry["miss"] = _nan_to_none(targets.miss[r])
        out.append(entry)
    return out


def _nan_to_none(values: np.ndarray) -> list[float | None]:
    return [None if np.isnan(v) else round(float(v), 3) for v in values]


def scenario_payload(
    scenario: Scenario,
    predictions: Mapping[str, Predictions],
    targets: Mapping[str, TargetMetrics | None],
) -> dict[str, Any]:
    """JSON-ready data of one scenario for the page (positions relative to ``origin``)."""
    tr = scenario.tracks
    cur = scenario.current_time_index
    sdc = scenario.sdc_track_index
    if 0 <= sdc < tr.num_tracks and tr.valid[sdc, cur]:
        origin = np.array([tr.x[sdc, cur], tr.y[sdc, cur]], np.float64)
    elif len(scenario.map.points_xyz.values):
        origin = scenario.map.points_xyz.values[:, :2].mean(axis=0)
    else:
        origin = np.zeros(2)
    origin = np.round(origin, 1)
    return {
        "id": scenario.scenario_id,
        "origin": origin.tolist(),
        "steps": scenario.num_steps,
        "current": cur,
        "times": np.round(scenario.timestamps_seconds, 3).tolist(),
        "sdc": sdc,
        "targets": scenario.tracks_to_predict.astype(int).tolist(),
        "map": _map_payload(scenario, origin),
        "signals": _signal_payload(scenario, origin),
        "agents": _agent_payload(scenario, origin),
        "predictions": [
            _prediction_payload(scenario, p, targets.get(name), origin)
            for name, p in predictions.items()
        ],
    }


def _metrics_of(predictions: Predictions, scenarios: Sequence[Scenario]) -> TargetMetrics | None:
    """Per-target metrics where every scenario has its future (else None: testing split)."""
    evaluable = [s for s in scenarios if s.num_steps > s.current_time_index + NUM_FUTURE_STEPS]
    if not evaluable:
        return None
    result = evaluate_predictions(
        predictions.challenge_modes(), evaluable, allow_missing=True, per_target=True
    )
    return result.targets


def _constants() -> dict[str, Any]:
    return {
        "map_styles": list(MAP_STYLES),
        "object_types": {int(t): t.name.lower() for t in ObjectType},
        "signal_states": {int(s): s.name.lower() for s in SignalState},
        "future_steps": NUM_FUTURE_STEPS,
        "time_names": list(CHALLENGE_CONFIG.time_names()),
        "target_hues": list(TARGET_HUES),
    }


def _asset(name: str) -> str:
    return resources.files("golfer.viz").joinpath(f"viewer_assets/{name}").read_text()


def viewer_html(data: dict[str, Any], title: str) -> str:
    """The page: template with the style, the data (JSON) and the script inlined."""
    blob = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return (
        _asset("viewer.html")
        .replace("{{TITLE}}", html.escape(title))
        .replace("{{STYLE}}", _asset("viewer.css"))
        .replace("{{DATA}}", blob)
        .replace("{{SCRIPT}}", _asset("viewer.js"))
    )


def write_viewer(
    path: str | Path,
    scenarios: Iterable[Scenario],
    predictions: Mapping[str, Predictions] | None = None,
    *,
    scenario_ids: Sequence[str] | None = None,
    max_scenarios: int | None = None,
    title: str = "golfer viewer",
    targets: Mapping[str, TargetMetrics] | None = None,
) -> Path:
    """Write the viewer of ``scenarios`` (and predictions by name) to ``path`` (atomically).

    ``targets`` are per-target metrics by predictions name, where already computed; otherwise
    they are computed here for scenarios that hold the future.

    Raises:
        DataError: ``scenario_ids`` were asked for and some are not in the data, or no scenario.
    """
    wanted = set(scenario_ids) if scenario_ids else None
    chosen: list[Scenario] = []
    for sc in scenarios:
        if wanted is not None and sc.scenario_id not in wanted:
            continue
        chosen.append(sc)
        if max_scenarios is not None and len(chosen) >= max_scenarios:
            break
        if wanted is not None and len(chosen) == len(wanted):
            break
    if wanted is not None and wanted - {s.scenario_id for s in chosen}:
        raise DataError(
            f"scenarios not found in the data: {sorted(wanted - {s.scenario_id for s in chosen})}"
        )
    if not chosen:
        raise DataError("no scenarios to show")
    preds = dict(predictions or {})
    metrics = {
        name: targets[name] if targets and name in targets else _metrics_of(p, chosen)
        for name, p in preds.items()
    }
    data = {
        "constants": _constants(),
        "files": list(preds),
        "scenarios": [scenario_payload(sc, preds, metrics) for sc in chosen],
    }
    atomic_write_text(path, viewer_html(data, title))
    return Path(path)
