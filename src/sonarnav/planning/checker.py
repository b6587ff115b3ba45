"""``check_planner(name)``: does a registered planner keep the planner contract?

As Gymnasium's ``check_env`` does for environments, it flies the planner through a fixed
set of observations — open space, a wall ahead, a ring of obstacles that traps it, at
hover and at speed — and checks that

* every decision is a ``Decision`` with a finite command: heading in (−π, π], speed in
  [0, v_max]; a chosen direction, if any, finite;
* ``decide`` leaves the certainty grid as it found it;
* ``reset(rng)`` clears every state kept between decisions: the same sequence of
  observations after a reset gives the same decisions, whatever was decided before;
* the same observations and generator give the same decisions (determinism);
* it never touches the truth world (any ``World`` attribute read during the check fails).

Problems are collected and raised together as one ``PlannerCheckError``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import GridGeometry
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning.base import Decision, Observation
from sonarnav.planning.registry import canonical_name, make_planner
from sonarnav.types import VehicleState
from sonarnav.world.truth import World

SIZE_CELLS = 80           # the check's grids: 80 × 80 cells of config.grid.cell_m


class PlannerCheckError(AssertionError):
    """A planner that breaks the contract; the message lists every problem found."""


def check_grids(config: Config) -> dict[str, CertaintyGrid]:
    """The check's certainty grids, vehicle at the centre heading +x: ``open`` (nothing
    mapped), ``wall`` (a wall 1.5 m ahead, 2.5 m long) and ``ring`` (occupied cells all
    round at 0.6 m, nothing free)."""
    res = config.grid.cell_m
    centre = SIZE_CELLS // 2
    grids = {}
    for kind in ("open", "wall", "ring"):
        grid = CertaintyGrid(GridGeometry(0.0, 0.0, res, SIZE_CELLS, SIZE_CELLS), config.grid)
        if kind == "wall":
            half = round(1.25 / res)
            grid.counts[centre - half:centre + half + 1, centre + round(1.5 / res)] = 20
        elif kind == "ring":
            iy, ix = np.mgrid[0:SIZE_CELLS, 0:SIZE_CELLS]
            r = detmath.hypot_array(ix - centre, iy - centre) * res
            grid.counts[(r >= 0.55) & (r <= 0.75)] = config.grid.c_max
        grids[kind] = grid
    return grids


def check_observations(config: Config) -> list[Observation]:
    """A fixed sequence of observations: each grid at hover and at full speed, with the
    goal ahead, to the side and behind."""
    sim, v = config.sim, config.vehicle
    out: list[Observation] = []
    for grid in check_grids(config).values():
        centre = (SIZE_CELLS // 2 + 0.5) * config.grid.cell_m
        for speed in (0.0, v.max_speed_mps):
            for bearing in (0.0, math.pi / 2, math.pi):
                goal = (centre + 5.0 * detmath.cos(bearing), centre + 5.0 * detmath.sin(bearing))
                state = VehicleState(centre, centre, 0.0, speed, v.altitude_m)
                out.append(Observation(grid, state, goal, 0.2 * len(out), sim.planner_period_s,
                                       sim.goal_tolerance_m))
    return out


def _command_problems(decision: object, config: Config, where: str) -> list[str]:
    if not isinstance(decision, Decision):
        return [f"{where}: decide returned {type(decision).__name__}, not a Decision"]
    c, problems = decision.command, []
    if not (math.isfinite(c.heading) and -math.pi - 1e-9 < c.heading <= math.pi + 1e-9):
        problems.append(f"{where}: command heading {c.heading!r} is not a finite angle in "
                        "(-pi, pi]")
    if not (math.isfinite(c.speed) and 0.0 <= c.speed <= config.vehicle.max_speed_mps):
        problems.append(f"{where}: command speed {c.speed!r} is not in "
                        f"[0, {config.vehicle.max_speed_mps}] m/s")
    if decision.direction is not None and not math.isfinite(decision.direction):
        problems.append(f"{where}: chosen direction {decision.direction!r} is not finite")
    return problems


def _summary(decision: object) -> tuple:
    if not isinstance(decision, Decision):
        return (repr(decision),)
    return (decision.command, decision.direction, decision.trapped, decision.searched)


@contextmanager
def _truth_forbidden() -> Iterator[None]:
    """Every read of a ``World`` attribute fails while the block runs."""
    def forbidden(self, name):
        raise PlannerCheckError(f"the planner read World.{name}: planners must not see "
                                "the truth world")

    World.__getattribute__ = forbidden  # type: ignore[method-assign]
    try:
        yield
    finally:
        del World.__getattribute__


def _run(planner, observations: list[Observation], seed: int, config: Config,
         label: str) -> tuple[list[tuple], list[str]]:
    planner.reset(np.random.default_rng(seed))
    summaries, problems = [], []
    for i, observation in enumerate(observations):
        before = observation.grid.counts.copy()
        decision = planner.decide(observation)
        where = f"{label}, observation {i}"
        problems += _command_problems(decision, config, where)
        if not np.array_equal(before, observation.grid.counts):
            problems.append(f"{where}: decide changed the certainty grid")
        summaries.append(_summary(decision))
    return summaries, problems


def check_planner(name: str, config: Config | None = None) -> None:
    """Check the registered planner ``name`` against the contract (see the module
    docstring); raises ``PlannerCheckError`` listing every problem, returns None if
    there is none."""
    config = config or Config()
    name = canonical_name(name)
    planner = make_planner(name, config)
    observations = check_observations(config)
    problems = []
    if getattr(planner, "name", None) != name:
        problems.append(f"planner.name is {getattr(planner, 'name', None)!r}, "
                        f"registered as {name!r}")
    try:
        with _truth_forbidden():
            first, found = _run(planner, observations, 0, config, "first run")
            problems += found
            again, _ = _run(planner, observations, 0, config, "after reset")
            fresh, _ = _run(make_planner(name, config), observations, 0, config, "fresh")
            _run(planner, observations[::-1], 1, config, "reversed")   # leave other state
            after_other, _ = _run(planner, observations, 0, config, "after other run")
    except PlannerCheckError as exc:
        problems.append(str(exc))
    else:
        if again != first or after_other != first:
            problems.append("reset(rng) does not clear the planner's state: the same "
                            "observations after a reset give other decisions")
        if fresh != first:
            problems.append("a fresh planner and a reset one decide differently on the "
                            "same observations and generator")
    if problems:
        raise PlannerCheckError(f"planner {name!r} breaks the contract:\n  - "
                                + "\n  - ".join(problems))
