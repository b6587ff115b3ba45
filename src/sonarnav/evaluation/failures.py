"""Why an episode failed, told automatically from its outcome and the vehicle's own final
map (the Monte Carlo row's ``failure``; None for a reached goal).

* ``collision``, ``timeout`` (the time limit while still making progress), ``failsafe``,
  ``error``: the outcome itself;
* an episode the no-progress rule ended ("trapped") is judged on the certainty grid the
  vehicle had built by then, with ``route.plan_route`` (the vehicle radius plus half a
  cell blocked, relaxed to the radius alone) from where it stopped:

  - ``closed``: no way to the goal on its own map — a door or a gap its sonars' beam
    arcs closed (the truth has a way: every task is drawn with one);
  - ``unexplored``: the only way leads through cells no beam has declared free, farther
    than ``GOAL_ZONE_M`` from the goal — the vehicle did not explore where it had to;
  - ``stall``: a way through declared-free cells was open and the vehicle did not take
    it (it hovered, shuttled or circled).

The judgement uses the map only as the vehicle had it, never the truth world: it tells
what the vehicle could have known.
"""

from __future__ import annotations

import numpy as np

from sonarnav import detmath
from sonarnav.planning.route import RouteConfig, plan_route, undeclared

FAILURE_KINDS = ("collision", "timeout", "failsafe", "error", "closed", "unexplored", "stall")
GOAL_ZONE_M = 1.0      # cells this near the goal may be undeclared: it is rarely seen


def failure_kind(outcome: str, grid, final_xy, goal, radius_m: float) -> str | None:
    """The kind of failure (module docstring) of an episode that ended with ``outcome``
    at ``final_xy`` (m) with the certainty ``grid``, flying to ``goal`` (m) a vehicle of
    radius ``radius_m`` (m); None if it reached the goal."""
    if outcome == "reached":
        return None
    if outcome != "trapped":
        return outcome
    route = plan_route(grid, final_xy, goal, RouteConfig(), radius_m, 0.0)
    if not route.reachable:
        return "closed"
    g = grid.geometry
    ix, iy = g.world_to_cell(route.path[:, 0], route.path[:, 1])
    far = detmath.hypot_array(route.path[:, 0] - goal[0], route.path[:, 1] - goal[1]) \
        > GOAL_ZONE_M
    if np.any(undeclared(grid)[np.atleast_1d(iy), np.atleast_1d(ix)] & far):
        return "unexplored"
    return "stall"
