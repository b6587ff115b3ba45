"""Figures drawn from worlds, traces and decisions after the fact.

This package is the only part of sonarnav that imports matplotlib. Drawing functions take
an ``Axes`` and return the artists they added; figure builders return a ``Figure``.
"""

from sonarnav.plotting.flight import (
    comparison_figure,
    draw_beams,
    draw_certainty,
    draw_goal,
    draw_path,
    draw_vehicle,
    draw_world,
    flight_figure,
    save_figure,
    world_figure,
)
from sonarnav.plotting.inspect import inspect_episode, inspection_figure, save_inspection
from sonarnav.plotting.suite import draw_tasks, suite_figure

__all__ = ["comparison_figure", "draw_beams", "draw_certainty", "draw_goal", "draw_path",
           "draw_tasks", "draw_vehicle", "draw_world", "flight_figure", "inspect_episode",
           "inspection_figure", "save_figure", "save_inspection", "suite_figure",
           "world_figure"]
