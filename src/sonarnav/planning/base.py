"""The planner contract: ``Planner.decide(grid, pose, goal) -> Decision``.

A planner is a small object that turns the current certainty grid, the vehicle pose and
the goal into a ``Command`` (a desired heading and speed). The ``Decision`` that carries the
command also carries whatever a person wants to inspect afterwards (histograms, candidates,
search tree) in ``details``; planners never draw or print.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

from sonarnav.geometry import Pose, angle_diff
from sonarnav.types import Command

if TYPE_CHECKING:
    from sonarnav.config import Config
    from sonarnav.mapping.certainty import CertaintyGrid


@dataclass
class Decision:
    """One planner decision: the command plus everything worth inspecting.

    ``details`` is planner-specific (e.g. ``primary``, ``binary``, ``masked`` histograms,
    ``candidates``, ``tree``); ``trapped`` is True when no direction was free and the
    planner commanded its stop-and-turn manoeuvre; ``searched`` says whether a look-ahead
    search ran; ``compute_s`` is the wall time of ``decide`` (s).
    """

    command: Command
    trapped: bool = False
    searched: bool = False
    compute_s: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)


class Planner(Protocol):
    """What the simulation needs of a planner."""

    name: str

    def reset(self) -> None:
        """Forget state kept between decisions (start of an episode)."""

    def decide(self, grid: CertaintyGrid, pose: Pose, goal: tuple[float, float]) -> Decision:
        """Choose the next command."""


def cruise_speed(heading: float, yaw: float, max_speed: float) -> float:
    """Forward speed (m/s) for a commanded ``heading`` when the vehicle points at ``yaw``.

    Full speed straight ahead, slowing as cos(heading error) and hovering (speed 0, yaw
    in place) when the heading lies more than 90° off the nose: the quadrotor can yaw in
    place, so it never flies sideways into unmapped space.
    """
    return max_speed * max(0.0, math.cos(angle_diff(heading, yaw)))


def planner_names() -> list[str]:
    """Canonical names of the registered planners."""
    from sonarnav.planning import REGISTRY

    return sorted(REGISTRY)


def make_planner(name: str, config: Config) -> Planner:
    """Build the planner called ``name`` (aliases ``vfh+`` and ``vfh*`` accepted)."""
    from sonarnav.planning import ALIASES, REGISTRY

    key = ALIASES.get(name.lower(), name.lower())
    if key not in REGISTRY:
        accepted = ", ".join(sorted(REGISTRY) + sorted(ALIASES))
        raise ValueError(f"unknown planner {name!r} (accepted: {accepted})")
    return REGISTRY[key](config)
