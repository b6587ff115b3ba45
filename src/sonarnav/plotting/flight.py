"""Flight figures: truth with path, beams and goal (thesis fig. 3.1) beside the
certainty map (fig. 3.2).

Figures are built as ``matplotlib.figure.Figure`` objects, never through pyplot.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle

from sonarnav.geometry import Pose
from sonarnav.sensing.sonar import Beam

BEAM_COLOURS = {"forward": "tab:blue", "pan": "tab:orange"}
OUTCOME_COLOURS = {"reached": "tab:green", "collision": "tab:red", "timeout": "tab:purple",
                   "trapped": "tab:brown", "failsafe": "tab:orange", "error": "black"}
BELIEVED = "tab:cyan"   # the path the vehicle believed it flew (an estimated pose)


def _frame(ax, geometry_extent, title: str) -> None:
    x0, x1, y0, y1 = geometry_extent
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    ax.set_title(title)


def draw_world(ax, world):
    """Truth occupancy: obstacles black on white, in metres (``origin="lower"``)."""
    extent = world.geometry.extent
    image = ax.imshow(np.where(world.occupied, 0.0, 1.0), cmap="gray", vmin=0, vmax=1,
                      origin="lower", extent=extent, interpolation="nearest")
    # everything outside the map is solid: draw its edge as a wall
    border = Rectangle((extent[0], extent[2]), extent[1] - extent[0], extent[3] - extent[2],
                       fill=False, edgecolor="black", lw=3, zorder=3)
    ax.add_patch(border)
    _frame(ax, extent, f"{world.name}: truth")
    return [image, border]


def certainty_shade(counts: np.ndarray, grid_config) -> np.ndarray:
    """Grey level (0 black … 1 white) of each cell of a certainty map: 0 occupied
    (c ≥ threshold), 0.55 unexplored, lighter the fewer votes below the initial value."""
    c = counts.astype(float)
    return np.where(c >= grid_config.threshold, 0.0,
                    np.where(c < grid_config.initial,
                             1.0 - 0.35 * c / max(grid_config.initial, 1), 0.55))


def certainty_colours(grid_config) -> tuple[ListedColormap, BoundaryNorm]:
    """The colour map of the vote counts 0 … c_max (one grey per count, the
    ``certainty_shade`` of it) and the norm that puts each count in its own colour."""
    votes = np.arange(grid_config.c_max + 1)
    greys = certainty_shade(votes, grid_config)
    return (ListedColormap(np.repeat(greys[:, None], 3, axis=1)),
            BoundaryNorm(np.arange(grid_config.c_max + 2) - 0.5, grid_config.c_max + 1))


def draw_certainty(ax, counts: np.ndarray, geometry, grid_config, *, title="certainty map"):
    """Certainty map as in fig. 3.2: black occupied (c ≥ threshold), white declared free
    (c below the initial value), grey unexplored, with shades for the counts between
    (``certainty_shade``). The image holds the counts, so ``set_data(counts)`` updates
    it and ``certainty_colorbar`` explains it."""
    cmap, norm = certainty_colours(grid_config)
    image = ax.imshow(counts, cmap=cmap, norm=norm, origin="lower",
                      extent=geometry.extent, interpolation="nearest")
    _frame(ax, geometry.extent, title)
    return [image]


def certainty_colorbar(fig, image, ax, grid_config, **options):
    """A colour bar of the vote counts beside ``ax``: free below the initial value,
    unexplored from it, occupied from the threshold (thesis §3.1–3.2)."""
    g = grid_config
    bar = fig.colorbar(image, ax=ax, ticks=sorted({0, g.initial, g.threshold, g.c_max}),
                       **options)
    bar.set_label(f"votes c: free < {g.initial} ≤ unexplored < {g.threshold} ≤ occupied",
                  fontsize=8)
    bar.ax.tick_params(labelsize=8)
    return bar


def legend_below(ax, handles=None, *, ncol: int = 3, fontsize: float = 8):
    """The legend of ``ax`` below it, outside the map, so it hides nothing."""
    kwargs = {} if handles is None else {"handles": handles}
    return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=ncol,
                     fontsize=fontsize, frameon=False, **kwargs)


def certainty_legend() -> list[Rectangle]:
    """Legend handles for the three shades of a certainty map."""
    return [Rectangle((0, 0), 1, 1, facecolor=shade, edgecolor="0.3", label=label)
            for shade, label in (("black", "occupied (c ≥ threshold)"),
                                 ("white", "declared free"), ("0.55", "unexplored"))]


def draw_path(ax, trace, *, colour="tab:red", label="path"):
    """The flown path and the start pose."""
    (line,) = ax.plot(trace.x, trace.y, color=colour, lw=1.6, label=label)
    (start,) = ax.plot([trace.start.x], [trace.start.y], "o", color=colour, ms=5,
                       label="start")
    return [line, start]


def believed_differs(trace) -> bool:
    """True when the on-board estimate of the flight is not the true pose (the vehicle
    flew on an estimated pose)."""
    return not (np.array_equal(trace.est_x, trace.x) and np.array_equal(trace.est_y, trace.y))


def draw_believed(ax, trace, until_s: float | None = None) -> list:
    """The believed path (the on-board estimate, the frame of the vehicle's map) and,
    thin, the true path, up to ``until_s`` (s; the whole flight if None), with the true
    position at that time; nothing when the flight was on the true pose."""
    if not believed_differs(trace):
        return []
    n = len(trace.t) if until_s is None else int(np.searchsorted(trace.t, until_s + 1e-9))
    n = max(n, 1)
    (est,) = ax.plot(trace.est_x[:n], trace.est_y[:n], color=BELIEVED, lw=1.2, ls="--",
                     label="believed path")
    (true,) = ax.plot(trace.x[:n], trace.y[:n], color="tab:red", lw=0.8, alpha=0.7,
                      label="true path")
    (here,) = ax.plot([trace.x[n - 1]], [trace.y[n - 1]], "x", color="tab:red", ms=7,
                      mew=1.5, label="true position")
    return [est, true, here]


def draw_goal(ax, goal, tolerance_m: float):
    """The goal: a red square as in fig. 3.1, of side twice the goal tolerance."""
    side = max(2 * tolerance_m, 0.2)
    patch = Rectangle((goal[0] - side / 2, goal[1] - side / 2), side, side, color="red",
                      zorder=5, label="goal")
    ax.add_patch(patch)
    return [patch]


def draw_vehicle(ax, pose: Pose, radius_m: float):
    """The vehicle's disc and a nose tick."""
    disc = Circle(pose.xy, radius_m, fill=False, color="black", lw=1.2, zorder=6)
    ax.add_patch(disc)
    (nose,) = ax.plot([pose.x, pose.x + 1.6 * radius_m * np.cos(pose.yaw)],
                      [pose.y, pose.y + 1.6 * radius_m * np.sin(pose.yaw)], color="black",
                      lw=1.2, zorder=6)
    return [disc, nose]


def beam_outline(reading, beam, n: int = 24) -> np.ndarray:
    """Outline ``(n·2, 2)`` of the beam of ``reading`` out to its range (or max range)."""
    reach = reading.range_m if np.isfinite(reading.range_m) else beam.max_range_m
    local = beam.outline(reach, n)
    c, s = np.cos(reading.heading), np.sin(reading.heading)
    return np.stack([reading.x + c * local[:, 0] - s * local[:, 1],
                     reading.y + s * local[:, 0] + c * local[:, 1]], 1)


def draw_beams(ax, readings, beam):
    """The latest beam of each sonar: filled to its return, dashed when nothing came back."""
    artists = []
    for reading in readings:
        colour = BEAM_COLOURS.get(reading.sonar, "tab:gray")
        returned = bool(np.isfinite(reading.range_m))
        patch = Polygon(beam_outline(reading, beam), closed=True, alpha=0.3 if returned else 0.1,
                        facecolor=colour, edgecolor=colour, ls="-" if returned else "--",
                        label=f"{reading.sonar} sonar", zorder=4)
        ax.add_patch(patch)
        artists.append(patch)
    return artists


def _latest_readings(trace):
    latest = {}
    for reading in trace.readings:
        latest[reading.sonar] = reading
    return list(latest.values())


def flight_figure(episode, config, *, planner_name: str = "", title: str | None = None):
    """Truth with path, latest beams and goal (left) beside the certainty map (right).

    On an estimated pose (``localization.method`` other than ``truth``) the left panel
    also draws the path the vehicle believed it flew, and the right one — the map it
    built on that belief — draws the believed path."""
    trace = episode.trace
    if trace is None:
        raise ValueError("flight_figure needs an episode run with record=True")
    world = trace.world
    width, height = world.size_m
    fig = Figure(figsize=(13.0, 1.3 + 6.0 * min(max(height / width, 0.4), 1.4)),
                 layout="constrained")
    left, right = fig.subplots(1, 2)
    draw_world(left, world)
    final = Pose(trace.x[-1], trace.y[-1], trace.yaw[-1])
    draw_path(left, trace, colour=OUTCOME_COLOURS.get(episode.outcome, "tab:red"),
              label="true path")
    believed = believed_differs(trace)
    if believed:
        left.plot(trace.est_x, trace.est_y, color=BELIEVED, lw=1.2, ls="--",
                  label="believed path")
    draw_beams(left, _latest_readings(trace), Beam.from_config(config.sonar))
    draw_goal(left, trace.goal, config.sim.goal_tolerance_m)
    draw_vehicle(left, final, config.vehicle.radius_m)
    legend_below(left)
    grid = episode.grid
    (image,) = draw_certainty(right, grid.counts, grid.geometry, grid.config,
                              title=f"certainty map at {episode.time_s:.1f} s")
    if believed:   # the map was built on the believed pose: its path is the map's frame
        right.plot(trace.est_x, trace.est_y, color=BELIEVED, lw=0.9, ls="--",
                   label="believed path")
    else:
        right.plot(trace.x, trace.y, color="tab:red", lw=0.8, alpha=0.6, label="path")
    draw_goal(right, trace.goal, config.sim.goal_tolerance_m)
    x0, x1, y0, y1 = world.geometry.extent
    right.set_xlim(x0, x1)
    right.set_ylim(y0, y1)
    legend_below(right, [*right.get_legend_handles_labels()[0], *certainty_legend()])
    certainty_colorbar(fig, image, right, grid.config, shrink=0.8)
    head = title or (f"{world.name} — {planner_name}: {episode.outcome} in "
                     f"{episode.time_s:.1f} s, path {episode.path_length_m:.1f} m")
    if believed and title is None:
        e = episode.pose_error
        head += (f"; {config.localization.method}: pose error {e.ate_rmse_m:.2f} m RMS, "
                 f"{e.final_m:.2f} m at the end")
    fig.suptitle(head)
    return fig


def comparison_figure(episodes, config, names):
    """One panel per planner: the truth, the flown path, coloured by outcome, and the goal.

    ``episodes`` are recorded episodes of the same world, start and goal; ``names`` label
    them (e.g. the planner names).
    """
    world = episodes[0].trace.world
    width, height = world.size_m
    n = len(episodes)
    fig = Figure(figsize=(6.2 * n, 1.2 + 6.0 * min(max(height / width, 0.4), 1.4)),
                 layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, n))
    for ax, episode, name in zip(axes, episodes, names, strict=True):
        trace = episode.trace
        draw_world(ax, world)
        draw_path(ax, trace, colour=OUTCOME_COLOURS.get(episode.outcome, "tab:red"))
        draw_goal(ax, trace.goal, config.sim.goal_tolerance_m)
        draw_vehicle(ax, Pose(trace.x[-1], trace.y[-1], trace.yaw[-1]),
                     config.vehicle.radius_m)
        ax.set_title(f"{name}: {episode.outcome} after {episode.time_s:.0f} s, "
                     f"path {episode.path_length_m:.1f} m")
        legend_below(ax)
    fig.suptitle(f"{world.name}: same start, goal and sensor-noise seed")
    return fig


def world_figure(world, *, goal_tolerance_m: float = 0.3, radius_m: float = 0.27):
    """One world with its start pose and goal."""
    fig = Figure(figsize=(6.5, 6.5), layout="constrained")
    ax = fig.subplots()
    draw_world(ax, world)
    if world.start is not None:
        draw_vehicle(ax, world.start, radius_m)
        ax.plot([world.start.x], [world.start.y], "o", color="tab:blue", label="start")
    if world.goal is not None:
        draw_goal(ax, world.goal, goal_tolerance_m)
    w, h = world.size_m
    ax.set_title(f"{world.name} ({world.kind}, {w:.0f} m × {h:.0f} m)")
    if world.start is not None or world.goal is not None:
        legend_below(ax)
    return fig


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` (parents created).

    Figures are plain ``matplotlib.figure.Figure`` objects (no pyplot state, no backend
    switch), so saving works headless and leaves a user's interactive session alone.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path
