"""Planners: VFF (eq. 4.1–4.3), VFH (§4.1), VFH+ (eq. 4.7–4.20) and VFH* (§4.2).

``REGISTRY`` maps each canonical name to a factory ``(Config) -> Planner``; ``ALIASES``
maps accepted spellings (``vfh+``, ``vfh*``) to canonical names.
"""

from sonarnav.planning.base import Command, Decision, Planner, make_planner, planner_names
from sonarnav.planning.vff import VFFPlanner
from sonarnav.planning.vfh import VFHPlanner
from sonarnav.planning.vfh_plus import VFHPlusPlanner
from sonarnav.planning.vfh_star import VFHStarPlanner

REGISTRY = {
    "vff": VFFPlanner,
    "vfh": VFHPlanner,
    "vfh-plus": VFHPlusPlanner,
    "vfh-star": VFHStarPlanner,
}
ALIASES: dict[str, str] = {"vfh+": "vfh-plus", "vfh*": "vfh-star"}

__all__ = ["ALIASES", "REGISTRY", "Command", "Decision", "Planner", "VFFPlanner",
           "VFHPlanner", "VFHPlusPlanner", "VFHStarPlanner", "make_planner",
           "planner_names"]
