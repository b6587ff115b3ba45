"""Draw docs/images/grid_models.png: the certainty map of a 1.0 m door and of a 0.1 m post
for the thesis's voting and for arc carving (``grid.model``), after the same flights.

The door: route 3 of ``evaluation.map_probes.door_routes`` (approach from 1 m right of the
door, look to either side), seed 0. The post: circled once at 1.5 m, seed 0. The truth is
outlined in red; the mapped gap of the door is in each title.

    python docs/scripts/plot_grid_models.py [--out docs/images/grid_models.png]
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from sonarnav.config import PRESETS
from sonarnav.evaluation.map_probes import (
    door_gap_m,
    door_routes,
    door_world,
    fly_route,
    post_route,
    post_size,
    post_world,
)

MODELS = ("voting", "carving")


def draw(ax, episode, world, window, title):
    grid = episode.grid
    ax.imshow(grid.to_image(), cmap="gray", vmin=0, vmax=255, origin="lower",
              extent=grid.geometry.extent, interpolation="nearest")
    ax.contour(world.occupied.astype(float), levels=[0.5], colors="red", linewidths=0.8,
               origin="lower", extent=world.geometry.extent)
    trace = episode.trace
    ax.plot(trace.x, trace.y, color="tab:blue", lw=0.8)
    ax.set_xlim(window[0], window[1])
    ax.set_ylim(window[2], window[3])
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="docs/images/grid_models.png")
    args = parser.parse_args()
    fig, axes = plt.subplots(2, 2, figsize=(9, 9))
    door = door_world(1.0)
    start, waypoints = door_routes()[3]
    post = post_world()
    post_start, post_waypoints = post_route()
    for col, model in enumerate(MODELS):
        config = PRESETS["default"].with_overrides([f"grid.model={model}"])
        episode = fly_route(door, start, waypoints, config, 0, record=True)
        gap = door_gap_m(episode.grid, 1.0)
        draw(axes[0, col], episode, door, (2.5, 5.5, 3.5, 6.5),
             f"{model}: 1.0 m door, mapped gap {gap:.2f} m")
        episode = fly_route(post, post_start, post_waypoints, config, 0,
                              record=True)
        size = post_size(episode.grid)
        draw(axes[1, col], episode, post, (2.2, 5.8, 2.2, 5.8),
             f"{model}: 0.1 m post, {size.cells} cells, extent {size.extent_m:.2f} m")
    fig.suptitle("Certainty map (black occupied, white free, grey unknown); truth in red")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
