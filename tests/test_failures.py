"""The automatic kind of a failure (``evaluation.failures``) on maps and truth worlds built
by hand, one per kind, and in a Monte Carlo row; the truth's shortest path it uses."""

import numpy as np
import pytest

from helpers import drawn_map
from sonarnav.config import Config, GridConfig
from sonarnav.evaluation.experiment import make_experiment, run_episode_spec
from sonarnav.evaluation.failures import FAILURE_KINDS, failure_kind
from sonarnav.evaluation.tasks import FreeSpace, Task
from sonarnav.geometry import GridGeometry
from sonarnav.world import World, load_world

RES = 0.075
RADIUS = Config().vehicle.radius_m
START, GOAL = (1.0, 3.0), (7.0, 3.0)


def _map(*, walls=(), declared=None):
    """An 8 × 6 m map of 0.075 m cells (``helpers.drawn_map``)."""
    return drawn_map(8.0, 6.0, RES, walls, declared=declared, config=GridConfig(cell_m=RES))


WALL_WITH_DOOR = [(4.0, 0.0, 4.3, 2.6), (4.0, 3.6, 4.3, 6.0)]   # a 1 m door at y 2.6-3.6
POSTS = [(4.0, y, 4.15, y + 0.15) for y in np.arange(0.0, 6.0, 0.95)]   # 0.8 m gaps


def _truth(rects):
    """A truth world of 8 × 6 m on 0.05 m cells with the rectangles ``rects`` solid."""
    res = 0.05
    occupied = np.zeros((round(6.0 / res), round(8.0 / res)), dtype=bool)
    for x0, y0, x1, y1 in rects:
        occupied[round(y0 / res):round(y1 / res), round(x0 / res):round(x1 / res)] = True
    return World(occupied, GridGeometry(0.0, 0.0, res, occupied.shape[1], occupied.shape[0]))


SMEARED = _map(walls=[(3.9, 0.0, 4.4, 6.0)])    # the vehicle's map: one solid wall


@pytest.mark.parametrize(("truth", "grid", "kind"), [
    (_truth(WALL_WITH_DOOR), SMEARED, "door"),                   # the jambs' arcs closed it
    (_truth(POSTS), SMEARED, "thin gap"),                        # the posts' arcs closed it
    (_truth(WALL_WITH_DOOR), _map(walls=WALL_WITH_DOOR), "stall"),   # seen open
    (_truth(WALL_WITH_DOOR), _map(walls=WALL_WITH_DOOR, declared=[(0.0, 0.0, 4.0, 6.0)]),
     "exploration"),
    # undeclared only round the goal: still a known way
    (_truth(WALL_WITH_DOOR), _map(walls=WALL_WITH_DOOR, declared=[(0.0, 0.0, 6.3, 6.0)]),
     "stall"),
])
def test_a_trapped_episode_is_judged_on_the_vehicles_own_map(truth, grid, kind):
    assert failure_kind("trapped", truth, grid, START, GOAL, RADIUS) == kind


@pytest.mark.parametrize("outcome", ["collision", "timeout", "failsafe", "error"])
def test_the_other_failures_are_their_outcome_and_a_reached_goal_none(outcome):
    truth = _truth(WALL_WITH_DOOR)
    assert failure_kind(outcome, truth, SMEARED, START, GOAL, RADIUS) == outcome
    assert failure_kind("reached", truth, SMEARED, START, GOAL, RADIUS) is None
    assert outcome in FAILURE_KINDS


def test_the_truths_shortest_path_is_as_long_as_its_shortest_path_m():
    free = FreeSpace(_truth(WALL_WITH_DOOR), RADIUS)
    path = free.shortest_path(START, GOAL)
    assert path is not None
    cell = free.geometry.cell_to_world(*free.geometry.world_to_cell(*START))
    assert np.allclose(path[0], cell)
    length = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
    offset = float(np.hypot(START[0] - path[0, 0], START[1] - path[0, 1]))
    assert length + offset == pytest.approx(free.shortest_path_m(START, GOAL), abs=1e-9)
    assert ((path[:, 1] > 2.6) & (path[:, 1] < 3.6))[np.abs(path[:, 0] - 4.15) < 0.1].all()
    assert FreeSpace(_truth([(4.0, 0.0, 4.3, 6.0)]), RADIUS).shortest_path(START, GOAL) is None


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
            assert row["failure"] in ("door", "thin gap", "exploration", "stall")
