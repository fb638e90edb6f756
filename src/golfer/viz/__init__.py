"""Seeing scenarios and predictions: pictures and GIFs (matplotlib and Pillow, imported on use),
the web viewer (:mod:`golfer.viz.viewer`), SVG charts, and the headless browser that checks pages."""

from golfer.viz.animation import save_gif
from golfer.viz.draw import VizConfig, render_scenario, save_png
from golfer.viz.pictures import render_scenarios

__all__ = ["VizConfig", "render_scenario", "render_scenarios", "save_gif", "save_png"]
