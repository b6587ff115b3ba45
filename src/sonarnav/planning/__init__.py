"""Planners: VFF (eq. 4.1–4.3), VFH (§4.1), VFH+ (eq. 4.7–4.20), VFH* (§4.2), VFH* that
looks again before the trapped manoeuvre (``vfh-star-look``), an ArduPilot-style
BendyRuler (``bendy_ruler``), VFH* under a global route on the vehicle's own map
(``vfh_star_global``), and the same with an OMPL sampling planner as the global part
(``sampling``: ``rrt``, ``rrt-connect``, ``rrt-star``, ``informed-rrt-star``).

Each registers itself by name (``planning.registry.register``); importing this package
registers the built-in ones. ``make_planner(name, config)`` builds one,
``planner_names()`` lists them and ``check_planner(name)`` checks one against the
contract of ``planning.base``.
"""

from sonarnav.planning.base import Decision, Observation, Planner, cruise_speed
from sonarnav.planning.bendy_ruler import BendyRulerPlanner
from sonarnav.planning.checker import PlannerCheckError, check_planner
from sonarnav.planning.global_planner import global_names, make_global, register_global
from sonarnav.planning.look_again import LookAgainPlanner
from sonarnav.planning.registry import (
    canonical_name,
    make_planner,
    planner_aliases,
    planner_names,
    planner_summary,
    register,
    unregister,
)
from sonarnav.planning.route_incremental import IncrementalRoute  # global: "dijkstra"
from sonarnav.planning.sampling import SampledRoute  # global: "rrt", "rrt-connect", …
from sonarnav.planning.vff import VFFPlanner
from sonarnav.planning.vfh import VFHPlanner
from sonarnav.planning.vfh_plus import VFHPlusPlanner
from sonarnav.planning.vfh_star import VFHStarPlanner
from sonarnav.planning.vfh_star_global import GlobalVFHStarPlanner

__all__ = ["BendyRulerPlanner", "Decision", "GlobalVFHStarPlanner", "IncrementalRoute",
           "LookAgainPlanner", "Observation", "Planner", "PlannerCheckError",
           "SampledRoute", "VFFPlanner", "VFHPlanner", "VFHPlusPlanner", "VFHStarPlanner",
           "canonical_name", "check_planner", "cruise_speed", "global_names",
           "make_global", "make_planner", "planner_aliases", "planner_names",
           "planner_summary", "register", "register_global", "unregister"]
