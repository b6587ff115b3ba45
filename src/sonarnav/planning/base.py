"""The planner contract: ``Planner.reset(rng)`` then ``Planner.decide(Observation) -> Decision``.

A planner turns what the vehicle knows — its certainty grid, its state (pose and speed),
the goal and the time — into a ``Command`` (a desired heading and speed). It never sees
the truth world. The ``Decision`` carrying the command has typed fields for what every
planner shares and a typed, planner-specific ``record`` of what a person wants to inspect
afterwards (histograms, candidates, search tree); planners never draw or print.

The state in the observation is the on-board stack's estimate (``onboard.Autopilot``,
``localization.method``): the true state only with ``truth``, the perfect localisation
the thesis assumes (§2.1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from sonarnav import detmath
from sonarnav.geometry import Pose, angle_diff
from sonarnav.types import Command, VehicleState

if TYPE_CHECKING:
    from sonarnav.config import Config, GridConfig
    from sonarnav.mapping.certainty import CertaintyGrid


@dataclass(frozen=True)
class Observation:
    """What a planner is given at each decision.

    grid : the vehicle's certainty grid (read it, never change it).
    state : the vehicle's pose (m, rad) and forward speed (m/s).
    goal : the goal position (m, ``map`` frame).
    t_s : simulated time of the decision (s).
    period_s : time until the next decision (s): the command holds that long.
    goal_tolerance_m : distance to the goal that counts as reached (m).
    """

    grid: CertaintyGrid
    state: VehicleState
    goal: tuple[float, float]
    t_s: float
    period_s: float
    goal_tolerance_m: float

    @property
    def pose(self) -> Pose:
        """The vehicle's pose."""
        return self.state.pose


@dataclass(frozen=True)
class Decision:
    """One planner decision.

    command : what the vehicle does until the next decision.
    direction : the chosen direction of travel (rad, ``map`` frame); None while the
        planner is trapped or in its stop-and-turn manoeuvre.
    trapped : no direction was free and the planner began its stop-and-turn manoeuvre.
    searched : a look-ahead search ran.
    recovery : a recovery behaviour began (``planning.recovery``: the vehicle had
        stalled).
    record : a planner-specific, typed record of the intermediates (e.g.
        ``HistogramRecord``), or None.
    """

    command: Command
    direction: float | None = None
    trapped: bool = False
    searched: bool = False
    recovery: bool = False
    record: Any = None


class Planner(Protocol):
    """What the simulation needs of a planner (register one with ``@register``).

    A planner may also name the certainty-grid parameters of the map it plans on, as an
    attribute ``grid_config`` (a ``GridConfig``); the simulator then builds the vehicle's
    map with them instead of ``config.grid`` (see ``map_config``).
    """

    name: str

    def reset(self, rng: np.random.Generator) -> None:
        """Forget everything kept between decisions (start of an episode); ``rng`` is the
        planner's own generator for the episode."""

    def decide(self, observation: Observation) -> Decision:
        """Choose the next command."""


def map_config(planner: Planner, config: Config) -> GridConfig:
    """The certainty-grid parameters the vehicle maps with when flown by ``planner``: the
    planner's own ``grid_config`` if it names one (``vfh-star-global`` maps on finer
    cells), else ``config.grid`` (the thesis's planners)."""
    return getattr(planner, "grid_config", None) or config.grid


def cruise_speed(heading: float, yaw: float, max_speed: float) -> float:
    """Forward speed (m/s) for a commanded ``heading`` when the vehicle points at ``yaw``.

    Full speed straight ahead, slowing as cos(heading error) and hovering (speed 0, yaw
    in place) when the heading lies more than 90° off the nose: the quadrotor can yaw in
    place, so it never flies sideways into unmapped space.
    """
    return max_speed * max(0.0, detmath.cos(angle_diff(heading, yaw)))


def nominal_speed(heading: float, yaw: float, config: Config) -> float:
    """The speed (m/s) a planner commands towards ``heading`` before any other limit:
    ``cruise_speed`` with ``planner.slow_off_nose``, else v_max — the thesis's vehicle
    "does not slow down unless all viable directions are blocked" (§4.2)."""
    v_max = config.vehicle.max_speed_mps
    return cruise_speed(heading, yaw, v_max) if config.planner.slow_off_nose else v_max
