"""The web viewer: its data (hand-made scenario) and the page in headless Chromium (real WOMD)."""

from __future__ import annotations

import base64
import io
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from golfer.cli.main import main
from golfer.constants import MapFeatureKind
from golfer.errors import DataError
from golfer.predict.baseline import ConstantVelocityConfig, constant_velocity_scenario
from golfer.scenario import Scenario
from golfer.viz.viewer import MAP_STYLES, map_styles, scenario_payload, write_viewer
from tests.viz.test_draw import make_predictions, make_scenario


def page_data(path: Path) -> dict[str, Any]:
    text = path.read_text()
    blob = re.search(r'<script id="golfer-data" type="application/json">(.*?)</script>', text, re.S)
    assert blob is not None
    return json.loads(blob.group(1))


def test_map_styles_follow_the_feature_kinds() -> None:
    sc = make_scenario()
    names = [MAP_STYLES[s] for s in map_styles(sc)]
    assert names == [
        "lane",
        "line_yellow",
        "line_white_broken",
        "road_edge",
        "crosswalk",
        "stop_sign",
    ]
    assert sc.map.kinds[-1] == MapFeatureKind.STOP_SIGN


def test_payload_round_trips_positions() -> None:
    sc = make_scenario()
    pred = make_predictions(sc)
    d = scenario_payload(sc, {"m": pred}, {})
    origin = np.array(d["origin"])
    x = np.frombuffer(base64.b64decode(d["agents"]["x"]), "<f4").reshape(3, 91)
    np.testing.assert_allclose(x + origin[0], sc.tracks.x, atol=1e-4)
    p0, _ = d["predictions"][0]
    assert p0["track"] == 1 and p0["prob"] == [0.7, 0.2, 0.1]  # most likely first
    xy = np.frombuffer(base64.b64decode(p0["xy"]), "<f4").reshape(3, 80, 2)
    np.testing.assert_allclose(xy + origin, pred.trajectories_xy[0], atol=1e-4)
    assert d["signals"]["slots"] == 1 and d["targets"] == [0, 2]


def test_written_page_holds_data_script_and_metrics(tmp_path: Path) -> None:
    sc = make_scenario()
    path = write_viewer(
        tmp_path / "v.html", [sc, make_scenario("viz-1")], {"m": make_predictions(sc)}
    )
    text = path.read_text()
    assert "<script" in text and "golferViewer" in text and "http" not in text.split("<style>")[0]
    data = page_data(path)
    assert [s["id"] for s in data["scenarios"]] == ["viz-0", "viz-1"]
    p = data["scenarios"][0]["predictions"][0][0]
    assert p["min_ade"][0] == pytest.approx(0.0, abs=1e-3)  # mode 0 is the ground truth
    assert data["scenarios"][1]["predictions"] == [[]]
    with pytest.raises(DataError, match="not found"):
        write_viewer(tmp_path / "w.html", [sc], scenario_ids=["nope"])
    assert not (tmp_path / "w.html").exists()


# --- in the browser, on the real WOMD files ---------------------------------------------------------
def cv(scenario: Scenario, factors: tuple[float, ...]) -> Any:
    return constant_velocity_scenario(scenario, ConstantVelocityConfig(factors))


@pytest.fixture(scope="module")
def real_viewer(
    tmp_path_factory: pytest.TempPathFactory, one_scenario_path: Path, scenario_input_path: Path
) -> tuple[Path, list[Scenario]]:
    """Viewer of both real scenarios with two predictions files, written by ``golfer view``."""
    from golfer.io import read_scenarios
    from golfer.predictions import Predictions

    out = tmp_path_factory.mktemp("viewer")
    scenarios = [next(iter(read_scenarios(p))) for p in (scenario_input_path, one_scenario_path)]
    for name, factors in (("fast", (0.5, 1.0, 1.5)), ("slow", (0.3, 0.6))):
        parts = [cv(s, factors) for s in scenarios]
        Predictions(
            **{
                k: np.concatenate([getattr(p, k) for p in parts])
                for k in parts[0].__dataclass_fields__
            }
        ).save(out / f"{name}.npz")
    data = out / "both.tfrecord"
    data.write_bytes(scenario_input_path.read_bytes() + one_scenario_path.read_bytes())
    args = ["view", "--data", str(data), "--out", str(out / "viewer.html")]
    args += [
        "--predictions",
        str(out / "fast.npz"),
        "--predictions",
        f"baseline={out / 'slow.npz'}",
    ]
    assert main(args) == 0
    return out / "viewer.html", scenarios


def open_viewer(page: Any, path: Path, fragment: str = "") -> None:
    page.goto(path.as_uri() + fragment)
    page.wait_for_function("window.golferViewer && window.golferViewer.ready")


def is_white(rgba: list[int]) -> bool:
    return min(rgba[:3]) > 245


def test_viewer_draws_agents_and_modes(page: Any, real_viewer: tuple[Path, list[Scenario]]) -> None:
    path, (big, _) = real_viewer
    open_viewer(page, path)
    v = "window.golferViewer"
    info = page.evaluate(f"{v}.info()")
    assert info == {"id": big.scenario_id, "agents": 257, "mapPoints": 9257, "steps": 91}
    drawn = page.evaluate(f"{v}.drawn")
    assert drawn["agents"] == int(big.tracks.valid[:, 10].sum())
    assert drawn["modes"] == len(big.tracks_to_predict) * (3 + 2)
    for a in big.tracks_to_predict.tolist():  # each target's box is drawn (red outline or fill)
        x, y = page.evaluate(f"{v}.agentScreen({a})")
        assert not is_white(page.evaluate(f"{v}.pixel({x}, {y})"))
    # A fast vehicle's likeliest mode, half-way: coloured in that target's hue.
    vehicle = next(
        int(big.tracks.ids[a]) for a in big.tracks_to_predict if big.tracks.object_types[a] == 1
    )
    x, y = page.evaluate(f"{v}.modePointScreen(0, {vehicle}, 0, 60)")
    r, g, b, _ = page.evaluate(f"{v}.pixel({x}, {y})")
    assert max(r, g, b) - min(r, g, b) > 60  # saturated, not the grey/black of map or truth
    assert page.errors == []


def test_slider_toggles_search_and_hover(
    page: Any, real_viewer: tuple[Path, list[Scenario]]
) -> None:
    path, (big, small) = real_viewer
    open_viewer(page, path)
    v = "window.golferViewer"
    sdc = big.sdc_track_index
    before = page.evaluate(f"{v}.agentScreen({sdc})")
    page.eval_on_selector(
        "#slider", "el => { el.value = '60'; el.dispatchEvent(new Event('input')); }"
    )
    assert page.evaluate(f"{v}.step") == 60
    assert page.inner_text("#time").startswith("t = +5.0 s")
    after = page.evaluate(f"{v}.agentScreen({sdc})")
    assert np.hypot(after[0] - before[0], after[1] - before[1]) > 5  # the SDC moved on screen
    assert page.evaluate(f"{v}.drawn")["agents"] == int(big.tracks.valid[:, 60].sum())

    n_targets = len(big.tracks_to_predict)
    track = int(big.tracks.ids[big.tracks_to_predict[0]])
    x, y = page.evaluate(f"{v}.modePointScreen(0, {track}, 0, 79)")
    shown = page.evaluate(f"{v}.pixel({x}, {y})")
    page.click(f"#targets input[data-track='{track}']")
    assert page.evaluate(f"{v}.drawn")["modes"] == (n_targets - 1) * 5
    assert page.evaluate(f"{v}.pixel({x}, {y})") != shown  # its end point is gone
    page.click(f"#targets input[data-track='{track}']")
    page.click("#files input[data-file='1']")  # hide the second predictions file
    assert page.evaluate(f"{v}.drawn")["modes"] == n_targets * 3
    page.click("input[data-layer='predictions']")
    assert page.evaluate(f"{v}.drawn")["modes"] == 0

    page.fill("#search", small.scenario_id[:6])
    hidden = page.eval_on_selector_all("#scenarios li", "els => els.map(e => e.hidden)")
    assert hidden == [True, False]
    page.click("#scenarios li:not([hidden])")
    assert page.evaluate(f"{v}.info()")["id"] == small.scenario_id
    assert page.evaluate(f"{v}.info()")["mapPoints"] == 19636

    a = int(small.tracks_to_predict[1])  # vehicle 1676, valid at the current step
    page.evaluate(f"{v}.setStep(10)")
    x, y = page.evaluate(f"{v}.agentScreen({a})")
    box = page.locator("#canvas").bounding_box()
    page.mouse.move(box["x"] + x, box["y"] + y)  # agentScreen is relative to the canvas
    tip = page.inner_text("#tip")
    assert "track 1676" in tip and "vehicle" in tip and "m/s" in tip and "minADE" in tip
    assert page.errors == []


def test_link_to_a_target_and_screenshot(
    page: Any, real_viewer: tuple[Path, list[Scenario]]
) -> None:
    from PIL import Image

    path, (_, small) = real_viewer
    open_viewer(page, path, f"#scenario={small.scenario_id}&track=1675")
    assert page.evaluate("window.golferViewer.info()")["id"] == small.scenario_id
    assert page.inner_text("#scenarios li.active") == small.scenario_id
    page.keyboard.press("Space")  # play: the step advances at 10 Hz
    page.wait_for_function("window.golferViewer.step > 12")
    page.keyboard.press("Space")
    rgb = np.asarray(Image.open(io.BytesIO(page.locator("#canvas").screenshot())).convert("RGB"))
    assert (rgb < 245).any(axis=-1).mean() > 0.05  # far from blank
    assert len(np.unique(rgb.reshape(-1, 3) // 16, axis=0)) > 20
    assert page.errors == []


def test_frame_time_on_the_largest_real_file(
    page: Any, real_viewer: tuple[Path, list[Scenario]], record_property: Any
) -> None:
    """Reported, not asserted (speed lives in bench/viewer_frame_time.py)."""
    path, (big, small) = real_viewer
    open_viewer(page, path)
    for sc in (big, small):
        page.evaluate(f"window.golferViewer.select('{sc.scenario_id}')")
        stats = page.evaluate("window.golferViewer.benchmark(30)")
        assert stats["frames"] == 30 and stats["mean_ms"] > 0
        record_property(f"frame_ms_{sc.scenario_id}", stats["mean_ms"])
        print(f"viewer frame time, {sc.scenario_id}: {stats}")
