"""GIF speed: seconds per scenario of golfer's animation against the earlier renderer.

Both write the same animation frames (every 2nd of 91 steps, the same figure size and dpi) of the
real WOMD scenarios of ../shared/womd with six constant-velocity modes per target:

* ``new``: :func:`golfer.viz.animation.save_gif`: matplotlib draws the static picture once, Pillow
  draws agents, ground truth and predicted modes per frame, one shared palette;
* ``baseline``: the earlier renderer, reimplemented here as it was: the whole matplotlib figure
  redrawn for each frame (``render_scenario(step=...)``), each frame quantised on its own.

``--quick`` times the baseline on 6 frames and scales by the frame count (it is linear in frames:
one full figure draw each), and uses one scenario. The last line of output is one JSON object;
with ``--out`` it is also written there, stamped with commit, machine (and load) and command.

Usage: python bench/gif_speed.py [--quick] [--out bench/results/gif_speed.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from golfer.atomic import atomic_write_text
from golfer.io import read_scenarios
from golfer.predict.baseline import ConstantVelocityConfig, constant_velocity_scenario
from golfer.viz.animation import save_gif
from golfer.viz.draw import DEFAULT_CONFIG, _figure_rgb, _require, render_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_stamp import stamp

ROOT = Path(__file__).resolve().parents[1]
WOMD = Path(os.environ.get("GOLFER_SHARED_DIR", ROOT.parent / "shared")) / "womd"
FILES = ("motion_data_one_scenario.tfrecord", "womd_scenario_input.tfrecord")
STRIDE = 2


def baseline_gif(scenario, predictions, path: Path, max_frames: int | None) -> int:  # type: ignore[no-untyped-def]
    """The earlier save_gif: one full figure per frame; returns the frames drawn."""
    image = _require()
    config = replace(DEFAULT_CONFIG, dpi=DEFAULT_CONFIG.gif_dpi)
    steps = list(range(0, scenario.num_steps, STRIDE))[:max_frames]
    frames = []
    for step in steps:
        fig = render_scenario(scenario, predictions, step=step, config=config, show_future=False)
        frames.append(
            image.fromarray(_figure_rgb(fig)).convert("P", palette=image.Palette.ADAPTIVE)
        )
    frames[0].save(
        path, format="GIF", save_all=True, append_images=frames[1:], duration=150, loop=0
    )
    return len(steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one scenario, 6 baseline frames")
    parser.add_argument("--out", default=None, help="also write the JSON here")
    args = parser.parse_args()
    files = FILES[:1] if args.quick else FILES
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in files:
            sc = next(iter(read_scenarios(WOMD / name)))
            pred = constant_velocity_scenario(
                sc, ConstantVelocityConfig((0.0, 0.5, 0.8, 1.0, 1.2, 1.5))
            )
            total = len(range(0, sc.num_steps, STRIDE))
            t0 = time.perf_counter()
            save_gif(sc, Path(tmp) / "new.gif", pred, stride=STRIDE)
            new_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            drawn = baseline_gif(sc, pred, Path(tmp) / "old.gif", 6 if args.quick else None)
            base_s = (time.perf_counter() - t0) * total / drawn
            results[name] = {
                "scenario_id": sc.scenario_id,
                "agents": sc.tracks.num_tracks,
                "map_points": len(sc.map.points_xyz.values),
                "frames": total,
                "new_s": new_s,
                "baseline_s": base_s,
                "baseline_frames_timed": drawn,
                "speedup": base_s / new_s,
            }
            print(f"{name}: new {new_s:.2f} s, baseline {base_s:.2f} s", file=sys.stderr)
    out = {"bench": "gif_speed", **stamp(), "results": results}
    if args.out:
        atomic_write_text(args.out, json.dumps(out, indent=2) + "\n")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
