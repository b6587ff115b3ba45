"""Behaviour scenarios of thesis figures 5.1–5.12, with fixed seeds.

All planners share the default parameters (no per-world tuning). VFH* must reach the
goal without collision in all six worlds; VFH must show the failure modes the thesis
reports for it: it never gets round the long wall (fig. 5.6) and it chatters in front
of the perpendicular wall (fig. 5.5), reversing its heading more often than VFH*.
"""

import numpy as np
import pytest

from sonarnav.config import Config
from sonarnav.planning import make_planner
from sonarnav.sim import run_episode
from sonarnav.sim.metrics import heading_reversals
from sonarnav.world import load_world

SCENARIOS = ("unstructured", "room", "three-walls", "close-quarters", "perpendicular-wall",
             "long-wall")
SEEDS = (0, 1)
CONFIG = Config()


def fly(world_name: str, planner: str, seed: int):
    world = load_world(world_name)
    return run_episode(world, make_planner(planner, CONFIG), CONFIG,
                       np.random.default_rng(seed))


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("world_name", SCENARIOS)
def test_vfh_star_reaches_every_scenario_goal_without_collision(world_name, seed):
    episode = fly(world_name, "vfh-star", seed)
    assert episode.outcome == "reached", f"{world_name}: {episode.outcome}"
    assert episode.min_clearance_m > 0


@pytest.mark.parametrize("seed", SEEDS)
def test_vfh_never_gets_round_the_long_wall(seed):
    episode = fly("long-wall", "vfh", seed)
    assert episode.outcome != "reached"
    # it stays on the start side of the wall (y = 6 m), as in figure 5.6
    assert np.max(episode.trace.y) < 6.0


def test_vfh_chatters_in_front_of_the_perpendicular_wall_and_vfh_star_does_not():
    vfh = [heading_reversals(fly("perpendicular-wall", "vfh", s).trace) for s in SEEDS]
    star = [heading_reversals(fly("perpendicular-wall", "vfh-star", s).trace) for s in SEEDS]
    assert sum(vfh) > sum(star)
    assert max(star) <= 1                              # VFH* picks a side and keeps it
