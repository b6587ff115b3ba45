"""Why an episode failed, told automatically from its outcome and the vehicle's own final
map (the Monte Carlo row's ``failure``; None for a reached goal).

* ``collision``, ``timeout`` (the time limit while still making progress), ``failsafe``,
  ``error``: the outcome itself;
* an episode the no-progress rule ended ("trapped") is judged on the certainty grid the
  vehicle had built by then, with ``route.plan_route`` (the vehicle radius plus half a
  cell blocked, relaxed to the radius alone) from where it stopped:

  - no way to the goal on its own map (the truth has one: every task is drawn with
    one): where the shortest way on the truth map first enters a cell the vehicle's map
    blocks, the truth obstacles within ``LOOK_M`` of that cell tell a ``thin gap`` (each
    smaller than ``THIN_AREA_M2``: posts, legs, whose beam arcs closed the gap) from a
    ``door`` (a larger obstacle among them: a door's jamb, a wall, clutter);
  - ``exploration``: the only way leads through cells no beam has declared free,
    farther than ``GOAL_ZONE_M`` from the goal — the vehicle did not explore where it had
    to;
  - ``stall``: a way through declared-free cells was open and the vehicle did not take
    it (it hovered, shuttled or circled).

Whether there is a way is the vehicle's map's answer; only the door / thin-gap split
looks at the truth world (evaluation may: nothing on board sees it).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from sonarnav import detmath
from sonarnav.evaluation.tasks import FreeSpace
from sonarnav.planning.route import RouteConfig, clearance_field, plan_route, undeclared

FAILURE_KINDS = ("collision", "timeout", "failsafe", "error", "door", "thin gap",
                 "exploration", "stall")
GOAL_ZONE_M = 1.0      # cells this near the goal may be undeclared: it is rarely seen
LOOK_M = 0.6           # truth obstacles this near the first blocked cell closed the gap
THIN_AREA_M2 = 0.1     # a truth obstacle smaller than this is thin (a 0.35 m post)


def failure_kind(outcome: str, world, grid, final_xy, goal, radius_m: float) -> str | None:
    """The kind of failure (module docstring) of an episode in the truth ``world`` that
    ended with ``outcome`` at ``final_xy`` (m) with the certainty ``grid``, flying to
    ``goal`` (m) a vehicle of radius ``radius_m`` (m); None if it reached the goal."""
    if outcome == "reached":
        return None
    if outcome != "trapped":
        return outcome
    route = plan_route(grid, final_xy, goal, RouteConfig(), radius_m, 0.0)
    if not route.reachable:
        return closed_kind(world, grid, final_xy, goal, radius_m)
    g = grid.geometry
    ix, iy = g.world_to_cell(route.path[:, 0], route.path[:, 1])
    far = detmath.hypot_array(route.path[:, 0] - goal[0], route.path[:, 1] - goal[1]) \
        > GOAL_ZONE_M
    if np.any(undeclared(grid)[np.atleast_1d(iy), np.atleast_1d(ix)] & far):
        return "exploration"
    return "stall"


def closed_kind(world, grid, final_xy, goal, radius_m: float) -> str:
    """``thin gap`` or ``door`` for a way the vehicle's map closed (module docstring);
    ``door`` when the truth has no way either or the map blocks none of it."""
    truth = FreeSpace(world, radius_m).shortest_path(final_xy, goal)
    if truth is None:
        return "door"
    g = grid.geometry
    blocked = clearance_field(grid.occupied, g.resolution) <= radius_m   # relaxed, as tried
    ix, iy = g.world_to_cell(truth[:, 0], truth[:, 1])
    inside = g.contains_cell(ix, iy)
    hits = np.flatnonzero(inside & blocked[np.clip(iy, 0, g.height - 1),
                                           np.clip(ix, 0, g.width - 1)])
    if not len(hits):
        return "door"
    x, y = truth[hits[0]]
    w = world.geometry
    labels, _ = ndimage.label(world.occupied, structure=np.ones((3, 3), dtype=bool))
    cx, cy = w.cell_to_world(*np.meshgrid(np.arange(w.width), np.arange(w.height)))
    near = (labels > 0) & (detmath.hypot_array(cx - x, cy - y) <= LOOK_M + radius_m)
    areas = np.bincount(labels.ravel()) * (w.resolution * w.resolution)
    return "thin gap" if np.all(areas[np.unique(labels[near])] < THIN_AREA_M2) else "door"
