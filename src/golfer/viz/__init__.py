"""Pictures and GIFs of scenarios and predictions (matplotlib and Pillow, imported on use)."""

from golfer.viz.draw import VizConfig, render_scenario, render_scenarios, save_gif, save_png

__all__ = ["VizConfig", "render_scenario", "render_scenarios", "save_gif", "save_png"]
