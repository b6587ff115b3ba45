"""Global planners: the vehicle's own map + start + goal → a ``Route``, by name.

A layered planner is a global planner and a local one, as ArduPilot pairs Dijkstra with
BendyRuler and nav2 a planner with a controller: ``vfh-star-global`` is the global
planner ``dijkstra`` (``planning.route_incremental``) under local VFH*, and the sampling
planners (``rrt``, ``rrt-connect``, …: ``planning.sampling``) are the same composition
(``vfh_star_global.GlobalVFHStarPlanner``) with an OMPL planner as the global part.

A global planner follows ``GlobalPlanner``; ``@register_global(name)`` makes its factory
(``factory(config, radius_m)``) available to ``make_global(name, config, radius_m)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, TypeVar

import numpy as np

from sonarnav.config import Config
from sonarnav.config.schema import unknown
from sonarnav.planning.route import Route


class GlobalPlanner(Protocol):
    """The global part of a layered planner.

    ``plan`` returns the route from ``start_xy`` (m, the vehicle heading ``yaw`` rad)
    towards ``goal`` (m) on ``grid`` (the vehicle's own certainty grid) at time ``t_s``
    (s): ``Route.reachable`` False
    when it leads only towards the goal; ``Route.cost`` inf where the vehicle may not
    be. ``visit`` is told each position of the vehicle, ``mark_tried`` a place it could
    not pass (recovery); ``visits`` is the memory of visits per cell (None if kept by
    none). ``reset(rng)`` forgets everything: the start of an episode.
    """

    visits: np.ndarray | None

    def reset(self, rng: np.random.Generator | None = None) -> None: ...

    def visit(self, grid, x: float, y: float) -> None: ...

    def mark_tried(self, grid, x: float, y: float, radius_m: float,
                   visits: float) -> None: ...

    def plan(self, grid, start_xy, goal, t_s: float, yaw: float = 0.0) -> Route: ...


F = TypeVar("F", bound=Callable[[Config, float], GlobalPlanner])
_GLOBAL: dict[str, Callable[[Config, float], GlobalPlanner]] = {}


def register_global(name: str) -> Callable[[F], F]:
    """Decorator: ``factory(config, radius_m)`` builds the global planner ``name``. A
    name taken already is a ``ValueError``."""
    def decorate(factory: F) -> F:
        if name in _GLOBAL:
            raise ValueError(f"global planner {name!r} is registered already")
        _GLOBAL[name] = factory
        return factory

    return decorate


def global_names() -> list[str]:
    """The registered global planners, sorted."""
    return sorted(_GLOBAL)


def make_global(name: str, config: Config, radius_m: float) -> GlobalPlanner:
    """Build the global planner ``name`` for a vehicle of radius ``radius_m`` (m)."""
    if name not in _GLOBAL:
        raise unknown("global planner", name, list(_GLOBAL))
    return _GLOBAL[name](config, radius_m)
