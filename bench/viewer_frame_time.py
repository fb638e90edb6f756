"""Frame time of the web viewer in headless Chromium, on the real WOMD files of ../shared/womd.

For each scenario (``womd_scenario_input``: the largest file, 257 agents, 9,257 map points;
``motion_data_one_scenario``: 83 agents, 19,636 map points, 12 signals), the viewer is written with
two predictions files of constant-velocity modes (6 + 3 modes per target) and drawn in a
1200x800 page, each frame synchronously with a pixel readback so that rasterising is included:

* ``play``: the step advances every frame and the view stays (playback; the map is a cached
  bitmap);
* ``pan`` (the baseline): the view moves every frame, so the whole map is rasterised anew, as
  every frame would cost without the cache.

Chromium runs with ``--disable-gpu`` (software rasterising). Needs Playwright and the system
Chromium (``bash scripts/setup.sh dev``). The last line of output is one JSON object; with
``--out`` it is also written there, stamped with commit, machine and command.

Usage: python bench/viewer_frame_time.py [--quick] [--frames N] [--out bench/results/viewer_frame_time.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from golfer.atomic import atomic_write_text
from golfer.io import read_scenarios
from golfer.predict.baseline import ConstantVelocityConfig, constant_velocity_scenario
from golfer.predictions import Predictions
from golfer.viz.browser import chromium
from golfer.viz.viewer import write_viewer

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_stamp import stamp

ROOT = Path(__file__).resolve().parents[1]
WOMD = Path(os.environ.get("GOLFER_SHARED_DIR", ROOT.parent / "shared")) / "womd"
FILES = ("womd_scenario_input.tfrecord", "motion_data_one_scenario.tfrecord")


def _predictions(scenarios: list, factors: tuple[float, ...]) -> Predictions:
    parts = [constant_velocity_scenario(s, ConstantVelocityConfig(factors)) for s in scenarios]
    return Predictions(
        **{k: np.concatenate([getattr(p, k) for p in parts]) for k in parts[0].__dataclass_fields__}
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames (well under a minute)")
    parser.add_argument("--frames", type=int, default=180)
    parser.add_argument("--out", default=None, help="also write the JSON here")
    args = parser.parse_args()
    frames = 30 if args.quick else args.frames
    scenarios = [next(iter(read_scenarios(WOMD / f))) for f in FILES]
    results: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as tmp:
        page_path = Path(tmp) / "viewer.html"
        write_viewer(
            page_path,
            scenarios,
            {
                "six": _predictions(scenarios, (0.0, 0.5, 0.8, 1.0, 1.2, 1.5)),
                "three": _predictions(scenarios, (0.6, 1.0, 1.4)),
            },
        )
        with chromium() as browser:
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            page.goto(page_path.as_uri())
            page.wait_for_function("window.golferViewer && window.golferViewer.ready")
            for sc, name in zip(scenarios, FILES):
                page.evaluate(f"window.golferViewer.select('{sc.scenario_id}')")
                info = page.evaluate("window.golferViewer.info()")
                page.evaluate("window.golferViewer.benchmark(10)")  # warm-up
                play = page.evaluate(f"window.golferViewer.benchmark({frames})")
                pan = page.evaluate(f"window.golferViewer.benchmark({frames}, true)")
                results[name] = {
                    **info,
                    "drawn": page.evaluate("window.golferViewer.drawn"),
                    "play": play,
                    "pan_baseline": pan,
                    "play_fps": 1000.0 / play["mean_ms"],
                    "pan_fps": 1000.0 / pan["mean_ms"],
                }
                print(
                    f"{name}: play {play['mean_ms']:.1f} ms, pan {pan['mean_ms']:.1f} ms",
                    file=sys.stderr,
                )
    out = {"bench": "viewer_frame_time", "frames": frames, **stamp(), "results": results}
    if args.out:
        atomic_write_text(args.out, json.dumps(out, indent=2) + "\n")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
