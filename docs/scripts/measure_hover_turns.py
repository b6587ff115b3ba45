"""How often a planner's path makes the vehicle hover and turn: the Table 5.1 courses
A–D, each from its own start to its own goal, several noise seeds, per planner.

A *hover-turn* is a stretch of at least ``MIN_S`` in which the vehicle's true speed is
below ``HOVER_MPS`` while it yaws faster than ``TURN_RADPS`` — turning in place instead
of flying an arc (the first second of each flight, the turn onto the first heading, is
left out). Prints a markdown table per planner: episodes reached, hover-turns per
episode, the share of flight time spent in them, and flight time.

    python docs/scripts/measure_hover_turns.py [--seeds 5] [--planners P ...]
"""

from __future__ import annotations

import argparse

import numpy as np

from sonarnav.config import Config
from sonarnav.planning import make_planner
from sonarnav.sim import run_episode
from sonarnav.world import load_world

WORLDS = ("course-a", "course-b", "course-c", "course-d")
PLANNERS = ("vfh-star-global", "rrt-connect", "rrt-star", "dubins-rrt-star")
HOVER_MPS = 0.1
TURN_RADPS = 0.3
MIN_S = 0.2
SETTLE_S = 1.0


def hover_turns(t: np.ndarray, speed: np.ndarray, yaw_rate: np.ndarray) -> tuple[int, float]:
    """The hover-turns of one flight (module docstring) and their total time (s)."""
    turning = (speed < HOVER_MPS) & (np.abs(yaw_rate) > TURN_RADPS) & (t >= SETTLE_S)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], turning.astype(np.int8), [0]])))
    dt = float(np.median(np.diff(t)))
    lengths = (edges[1::2] - edges[::2]) * dt
    kept = lengths[lengths >= MIN_S - 1e-9]
    return len(kept), float(kept.sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--planners", nargs="+", default=list(PLANNERS))
    args = parser.parse_args()
    config = Config()
    print("| planner | reached | hover-turns per episode | time in them | flight time (mean) |"
          "\n|---|---|---|---|---|")
    for name in args.planners:
        reached, events, turning, flown = 0, 0, 0.0, 0.0
        episodes = 0
        for world_name in WORLDS:
            world = load_world(world_name)
            for seed in range(args.seeds):
                episode = run_episode(world, make_planner(name, config), config,
                                      np.random.default_rng(seed), record=True)
                trace = episode.trace
                assert trace is not None
                n, seconds = hover_turns(trace.t, trace.speed, trace.yaw_rate)
                episodes += 1
                reached += episode.outcome == "reached"
                events += n
                turning += seconds
                flown += float(trace.t[-1])
        print(f"| `{name}` | {reached}/{episodes} | {events / episodes:.1f} | "
              f"{100 * turning / flown:.1f} % | {flown / episodes:.1f} s |")


if __name__ == "__main__":
    main()
