"""Contact sheet of generated indoor worlds (``sonarnav worlds generate``): each world
with its tasks, start to goal, the tasks with a detour drawn apart."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from sonarnav.evaluation.indoor import MIN_DETOUR
from sonarnav.evaluation.tasks import Task
from sonarnav.plotting.flight import draw_world
from sonarnav.world import World

DETOUR_COLOUR, DIRECT_COLOUR = "tab:red", "tab:blue"


def draw_tasks(ax, tasks: list[Task], *, min_detour: float = MIN_DETOUR):
    """Each task as start (circle with a heading tick) → goal (star), joined by a dotted
    straight line; red where the task's ``detour`` (shortest path / straight line) is at
    least ``min_detour``, blue otherwise. Returns the artists."""
    artists = []
    for number, task in enumerate(tasks):
        colour = DETOUR_COLOUR if task.extra.get("detour", 1.0) >= min_detour else DIRECT_COLOUR
        (sx, sy), (gx, gy) = task.start.xy, task.goal
        artists += ax.plot([sx, gx], [sy, gy], ":", color=colour, lw=1.0)
        artists += ax.plot([sx], [sy], "o", color=colour, ms=5, mec="black", mew=0.5)
        artists += ax.plot([sx, sx + 0.6 * math.cos(task.start.yaw)],
                           [sy, sy + 0.6 * math.sin(task.start.yaw)], color=colour, lw=1.2)
        artists += ax.plot([gx], [gy], "*", color=colour, ms=10, mec="black", mew=0.5)
        artists.append(ax.annotate(str(number), (gx, gy), xytext=(4, 3),
                                   textcoords="offset points", fontsize=7, color=colour))
    return artists


def suite_figure(items: list[tuple[World, list[Task]]], *, columns: int = 3,
                 min_detour: float = MIN_DETOUR) -> Figure:
    """Contact sheet: one panel per world (at most ``columns`` per row), titled with its
    name, size and how many of its tasks have a detour ≥ ``min_detour``."""
    n_rows = math.ceil(len(items) / columns)
    n_cols = min(columns, len(items))
    fig = Figure(figsize=(4.6 * n_cols, 4.4 * n_rows + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n_rows, n_cols, squeeze=False)).ravel()
    for ax, (world, tasks) in zip(axes, items, strict=False):
        draw_world(ax, world)
        draw_tasks(ax, tasks, min_detour=min_detour)
        w, h = world.size_m
        detours = sum(t.extra.get("detour", 1.0) >= min_detour for t in tasks)
        ax.set_title(f"{world.name} ({w:.0f} m × {h:.0f} m): {detours}/{len(tasks)} "
                     f"detour ≥ {min_detour:g}", fontsize=9)
        ax.set_xlabel("x (m)", fontsize=8)
        ax.set_ylabel("y (m)", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes[len(items):]:
        ax.set_axis_off()
    handles = [Line2D([], [], ls="", marker="o", color="grey", mec="black", label="start"),
               Line2D([], [], ls="", marker="*", color="grey", mec="black", ms=10,
                      label="goal"),
               Line2D([], [], ls=":", color=DETOUR_COLOUR,
                      label=f"shortest path ≥ {min_detour:g} × straight line"),
               Line2D([], [], ls=":", color=DIRECT_COLOUR, label="more direct")]
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=9,
               frameon=False)
    return fig
