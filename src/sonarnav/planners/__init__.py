"""Planners: VFF (eq. 4.1–4.3), VFH (§4.1), VFH+ (eq. 4.7–4.20) and VFH* (§4.2).

``REGISTRY`` maps each canonical name to a factory ``(Config) -> Planner``.
"""

from sonarnav.planners.base import Command, Decision, Planner, make_planner, planner_names
from sonarnav.planners.vff import VFFPlanner

REGISTRY = {
    "vff": VFFPlanner,
}
ALIASES: dict[str, str] = {}

__all__ = ["ALIASES", "REGISTRY", "Command", "Decision", "Planner", "VFFPlanner",
           "make_planner", "planner_names"]
