"""A figure of an MCAP recording read back, laid out as a Foxglove session would show it:
a top-down 3D panel (certainty grid in the ``map`` colours, truth outlines when the
recording has them, path, vehicle, the latest sonar beams, the chosen direction and the
polar histogram round the vehicle) beside a Plot panel of the commanded speed and
heading over time.

Everything drawn comes from the file (``recording.mcap_recorder.read_recording``), nothing
from the simulation, so the figure shows what a recording holds.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure

from sonarnav.recording.mcap_recorder import grid_from_message, read_recording, recording_metadata

BACKGROUND = "#15151f"
# Foxglove's "map" colour mode: unknown grey-blue, free near-black, occupied light
MAP_COLOURS = ListedColormap(["#3c4a5c", "#20202b", "#e8e8e8"])


def _yaw(rotation: dict) -> float:
    """Rotation about +z (rad) of a quaternion that turns only about z."""
    return 2.0 * math.atan2(rotation["z"], rotation["w"])


def _compose(parent: dict, child: dict) -> tuple[float, float, float]:
    """(x, y, yaw) of frame ``child`` (a FrameTransform in ``parent``'s child frame)
    in the frame of ``parent``'s parent (2-D)."""
    px, py, pyaw = parent["translation"]["x"], parent["translation"]["y"], \
        _yaw(parent["rotation"])
    cx, cy = child["translation"]["x"], child["translation"]["y"]
    c, s = math.cos(pyaw), math.sin(pyaw)
    return px + c * cx - s * cy, py + s * cx + c * cy, pyaw + _yaw(child["rotation"])


def _rgba(colour: dict) -> tuple[float, float, float, float]:
    return (colour["r"], colour["g"], colour["b"], colour["a"])


def _read(path: str | Path):
    """The latest message of each topic, the latest beam of each sonar with the
    transforms it was drawn in, and the commanded speed (m/s) and heading (deg) series."""
    latest: dict[str, dict] = {}
    transforms: dict[str, dict] = {}
    beams: dict[str, tuple[dict, dict, dict]] = {}
    series: dict[str, list[float]] = defaultdict(list)
    for m in read_recording(path):
        if m.topic == "/tf":
            transforms[m.message["child_frame_id"]] = m.message
        elif m.topic.endswith("/beam"):
            frame = m.message["entities"][0]["frame_id"]
            beams[frame] = (m.message, transforms["base_link"], transforms[frame])
        elif m.topic == "/planner/command":
            series["t"].append(m.t_s)
            series["speed"].append(m.message["speed"])
            series["heading"].append(math.degrees(m.message["heading"]))
        if m.topic not in ("/tf", "/planner/command"):
            latest[m.topic] = m.message
    return latest, beams, series


def _draw_grids_and_path(ax, latest: dict[str, dict]) -> None:
    occupancy, geometry = grid_from_message(latest["/map/certainty"], "occupancy")
    classes = np.where(occupancy == 100, 2, np.where(occupancy == 0, 1, 0))
    ax.imshow(classes, cmap=MAP_COLOURS, vmin=0, vmax=2, origin="lower",
              extent=geometry.extent, interpolation="nearest")
    if "/map/truth" in latest:   # a simulated flight; a real one has no truth
        truth, geometry = grid_from_message(latest["/map/truth"], "occupancy")
        ax.contour(truth == 100, levels=[0.5], colors="#ff5c5c", linewidths=0.8,
                   extent=geometry.extent, origin="lower")
    poses = latest["/vehicle/path"]["poses"]
    ax.plot([p["position"]["x"] for p in poses], [p["position"]["y"] for p in poses],
            color="#4fc3f7", lw=1.6)
    goal = latest["/goal"]["pose"]["position"]
    ax.plot([goal["x"]], [goal["y"]], marker="*", ms=14, color="#ffd54f", ls="none")
    x0, x1, y0, y1 = geometry.extent
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def _draw_beams(ax, beams: dict[str, tuple[dict, dict, dict]]) -> None:
    for update, base, sonar in beams.values():
        x, y, yaw = _compose(base, sonar)
        line = update["entities"][0]["lines"][0]
        local = np.array([[p["x"], p["y"]] for p in line["points"]])
        c, s = math.cos(yaw), math.sin(yaw)
        ax.fill(x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1],
                color=_rgba(line["color"]), alpha=0.35, lw=0)


def _draw_decision(ax, scene_update: dict) -> None:
    entity = scene_update["entities"][0]
    for rose in entity["lines"]:
        points = np.array([[p["x"], p["y"]] for p in rose["points"] + rose["points"][:1]])
        colours = [_rgba(c) for c in rose["colors"] + rose["colors"][:1]]
        for i in range(len(points) - 1):
            ax.plot(points[i:i + 2, 0], points[i:i + 2, 1], color=colours[i], lw=1.2)
    for arrow in entity["arrows"]:
        start = arrow["pose"]["position"]
        heading = _yaw(arrow["pose"]["orientation"])
        length = arrow["shaft_length"] + arrow["head_length"]
        ax.annotate("", (start["x"] + length * math.cos(heading),
                         start["y"] + length * math.sin(heading)), (start["x"], start["y"]),
                    arrowprops={"arrowstyle": "-|>", "color": _rgba(arrow["color"]),
                                "lw": 1.5})


def _style(ax, title: str) -> None:
    ax.set_facecolor(BACKGROUND)
    ax.tick_params(colors="0.7", labelsize=8)
    ax.set_title(title, color="0.85", fontsize=9, loc="left")


def recording_figure(path: str | Path) -> Figure:
    """The Foxglove-like figure of the recording at ``path``."""
    latest, beams, series = _read(path)
    metadata = recording_metadata(path)
    fig = Figure(figsize=(12.0, 5.6), layout="constrained", facecolor=BACKGROUND)
    layout = fig.add_gridspec(2, 2, width_ratios=[1.35, 1.0])
    ax = fig.add_subplot(layout[:, 0])
    _draw_grids_and_path(ax, latest)
    _draw_beams(ax, beams)
    if "/planner/scene" in latest:
        _draw_decision(ax, latest["/planner/scene"])
    ax.set_aspect("equal")
    simulated = "world" in metadata     # a real flight's recording has no world
    _style(ax, f"3D (top-down, frame map) · {metadata.get('world', 'flown over MAVLink')} · "
               f"{metadata.get('planner', '')} · {metadata.get('outcome', '')}")
    speed_ax = fig.add_subplot(layout[0, 1])
    heading_ax = fig.add_subplot(layout[1, 1], sharex=speed_ax)
    for axis, key, label, colour in (
            (speed_ax, "speed", "/planner/command.speed (m/s)", "#81c784"),
            (heading_ax, "heading", "/planner/command.heading (deg)", "#ffb74d")):
        axis.plot(series["t"], series[key], color=colour, lw=1.2, drawstyle="steps-post")
        _style(axis, f"Plot · {label}")
        axis.grid(color="0.3", lw=0.5)
    clock = "simulated" if simulated else "the vehicle's clock"
    heading_ax.set_xlabel(f"log time (s, {clock})", color="0.7", fontsize=8)
    return fig
