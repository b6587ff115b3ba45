"""Fly one course with a planner and plot the flight beside the certainty map it built.

    python examples/fly_and_plot.py --world course-a --planner vfh-star --out out

``--time-limit`` shortens the flight (the test suite runs it with a few seconds).
"""

import argparse

import numpy as np

from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.plotting import flight_figure, save_figure


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="course-a", help="world name or map file")
    parser.add_argument("--planner", default="vfh-star", help="a registered planner")
    parser.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    parser.add_argument("--time-limit", type=float, default=180.0, help="seconds")
    parser.add_argument("--out", default="out", help="folder for the figure")
    args = parser.parse_args()

    config = Config().with_overrides([f"sim.time_limit_s={args.time_limit}"])
    world = load_world(args.world)
    episode = run_episode(world, make_planner(args.planner, config), config,
                          np.random.default_rng(args.seed))
    print(f"{world.name} · {args.planner}: {episode.outcome} after {episode.time_s:.1f} s, "
          f"{episode.path_length_m:.1f} m flown, {episode.steps} decisions")
    path = save_figure(flight_figure(episode, config, planner_name=args.planner),
                       f"{args.out}/flight_{world.name}_{args.planner}.png")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
