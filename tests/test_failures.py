"""The automatic kind of a failure (``evaluation.failures``) on maps built by hand, one per
kind, and in a Monte Carlo row."""

import pytest

from helpers import drawn_map
from sonarnav.config import Config, GridConfig
from sonarnav.evaluation.experiment import make_experiment, run_episode_spec
from sonarnav.evaluation.failures import FAILURE_KINDS, failure_kind
from sonarnav.evaluation.tasks import Task
from sonarnav.world import load_world

RES = 0.075
RADIUS = Config().vehicle.radius_m
START, GOAL = (1.0, 3.0), (7.0, 3.0)


def _map(*, walls=(), declared=None):
    """An 8 × 6 m map of 0.075 m cells (``helpers.drawn_map``)."""
    return drawn_map(8.0, 6.0, RES, walls, declared=declared, config=GridConfig(cell_m=RES))


WALL_WITH_DOOR = [(4.0, 0.0, 4.3, 2.6), (4.0, 3.6, 4.3, 6.0)]   # a 1 m door at y 2.6-3.6


@pytest.mark.parametrize(("grid", "kind"), [
    (_map(walls=[(4.0, 0.0, 4.3, 6.0)]), "closed"),              # the wall has no door
    (_map(walls=[(4.0, 0.0, 4.3, 2.9), (4.0, 3.2, 4.3, 6.0)]), "closed"),   # 0.3 m: smeared
    (_map(walls=WALL_WITH_DOOR), "stall"),                        # the door was seen open
    (_map(walls=WALL_WITH_DOOR, declared=[(0.0, 0.0, 4.0, 6.0)]), "unexplored"),
    # undeclared only round the goal: still a known way
    (_map(walls=WALL_WITH_DOOR, declared=[(0.0, 0.0, 6.3, 6.0)]), "stall"),
])
def test_a_trapped_episode_is_judged_on_the_vehicles_own_map(grid, kind):
    assert failure_kind("trapped", grid, START, GOAL, RADIUS) == kind


@pytest.mark.parametrize("outcome", ["collision", "timeout", "failsafe", "error"])
def test_the_other_failures_are_their_outcome_and_a_reached_goal_none(outcome):
    grid = _map(walls=[(4.0, 0.0, 4.3, 6.0)])
    assert failure_kind(outcome, grid, START, GOAL, RADIUS) == outcome
    assert failure_kind("reached", grid, START, GOAL, RADIUS) is None
    assert outcome in FAILURE_KINDS


def test_a_monte_carlo_row_carries_the_kind_its_final_map_gives():
    world = load_world("close-quarters")
    config = Config().with_overrides(["sim.time_limit_s=30", "sim.trapped_time_s=10"])
    tasks = [Task("close-quarters", world.start, world.goal, "cq")]
    rows = [run_episode_spec(spec)[0]
            for spec in make_experiment(tasks, ["vfh", "vfh-star"], runs=2, seed=1,
                                        config=config).specs()]
    assert any(r["outcome"] == "trapped" for r in rows)
    for row in rows:
        if row["outcome"] == "reached":
            assert row["failure"] is None
        elif row["outcome"] != "trapped":
            assert row["failure"] == row["outcome"]
        else:
            assert row["failure"] in ("closed", "unexplored", "stall")
