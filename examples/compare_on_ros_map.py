"""Compare planners on a ROS map of your own (nav2 / map_server YAML + PGM or PNG).

    python examples/compare_on_ros_map.py --map my_map.yaml --start 1 1 0 --goal 8 6

Without ``--map`` it first writes a small map (a 10 m × 8 m room with a wall across
its middle, open at one end) as a ROS map into a temporary folder, with the project's
map writer, and flies that. Every planner flies the same start, goal and noise seed.
"""

import argparse
import math
import tempfile
from pathlib import Path

import numpy as np

from sonarnav import Config, Pose, load_world, make_planner, run_episode
from sonarnav.geometry import GridGeometry
from sonarnav.plotting import comparison_figure, save_figure
from sonarnav.world.mapio import occupancy_to_pixels, write_ros_map


def demo_map(folder: Path) -> Path:
    """A 10 m × 8 m room at 0.05 m per pixel with a wall from the south wall to 2 m short
    of the north one, as ``demo-wall.yaml`` + ``demo-wall.pgm``; returns the YAML path."""
    geometry = GridGeometry(0.0, 0.0, 0.05, 200, 160)
    occupancy = np.zeros(geometry.shape, dtype=np.int8)
    occupancy[:3, :] = occupancy[-3:, :] = occupancy[:, :3] = occupancy[:, -3:] = 100
    occupancy[:120, 98:102] = 100          # x = 4.9 … 5.1 m, y = 0 … 6 m
    return write_ros_map(folder / "demo-wall.yaml", occupancy_to_pixels(occupancy), geometry)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", help="ROS map YAML (default: write a demo map)")
    parser.add_argument("--start", nargs=3, type=float, default=[2.0, 2.0, 90.0],
                        metavar=("X", "Y", "YAW_DEG"), help="start pose (m, m, degrees)")
    parser.add_argument("--goal", nargs=2, type=float, default=[8.0, 2.0], metavar=("X", "Y"),
                        help="goal (m)")
    parser.add_argument("--planners", nargs="+", default=["vfh", "vfh-plus", "vfh-star"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=120.0, help="seconds")
    parser.add_argument("--out", default="out", help="folder for the figure")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        world = load_world(args.map or demo_map(Path(tmp)))
    config = Config().with_overrides([f"sim.time_limit_s={args.time_limit}"])
    start = Pose(args.start[0], args.start[1], math.radians(args.start[2]))
    goal = (args.goal[0], args.goal[1])
    episodes = [run_episode(world, make_planner(name, config), config,
                            np.random.default_rng(args.seed), start=start, goal=goal)
                for name in args.planners]
    print(f"{'planner':10} {'outcome':10} {'time (s)':>9} {'path (m)':>9}")
    for name, episode in zip(args.planners, episodes, strict=True):
        print(f"{name:10} {episode.outcome:10} {episode.time_s:9.1f} "
              f"{episode.path_length_m:9.1f}")
    path = save_figure(comparison_figure(episodes, config, args.planners),
                       f"{args.out}/compare_{world.name}.png")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
