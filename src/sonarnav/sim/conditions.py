"""End conditions of an episode, checked after every physics tick (as nav2 composes its
goal and progress checkers).

Each condition gets the ``Tick`` that just happened and returns True when the episode
ends with its ``outcome``. The ``Simulator`` checks them in order — collision, goal,
progress, time limit — so a tick that both touches an obstacle and reaches the goal is a
collision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from sonarnav import detmath
from sonarnav.types import VehicleState


@dataclass(slots=True)
class Tick:
    """One physics tick that has just been taken (a slotted record, not frozen: one is
    made every tick, and a frozen dataclass costs five times as much to build; conditions
    read it and never change it).

    ``index`` the tick number after the step (1 for the first); ``t_s`` the time after
    it (s); ``before`` and ``after`` the vehicle states; ``step_m`` the distance flown
    (m); ``clearance_m`` the distance from the disc of the vehicle at ``after`` to the
    nearest obstacle (m, negative when overlapping); ``goal`` the goal (m).
    """

    index: int
    t_s: float
    before: VehicleState
    after: VehicleState
    step_m: float
    clearance_m: float
    goal: tuple[float, float]

    @property
    def goal_distance_m(self) -> float:
        """Distance from the vehicle to the goal after the tick (m)."""
        return detmath.hypot(self.goal[0] - self.after.x, self.goal[1] - self.after.y)


class EndCondition(Protocol):
    """Ends an episode with ``outcome`` when ``check`` returns True."""

    outcome: str

    def reset(self, state: VehicleState, goal: tuple[float, float]) -> None:
        """Start of an episode at ``state``."""

    def check(self, tick: Tick) -> bool:
        """True when the episode ends after ``tick``."""


class Collision:
    """The vehicle's disc of ``radius_m`` touched an obstacle of ``world`` during the tick.

    Clearance is 1-Lipschitz: every point of the step lies within ``step_m`` of its end,
    so the swept disc can only touch an obstacle when clearance(end) ≤ step_m; only then
    is the exact swept test ``world.collides`` run.
    """

    outcome = "collision"

    def __init__(self, world, radius_m: float) -> None:
        self.world = world
        self.radius_m = radius_m

    def reset(self, state: VehicleState, goal: tuple[float, float]) -> None:
        """Nothing to remember."""

    def check(self, tick: Tick) -> bool:
        return tick.clearance_m <= tick.step_m and self.world.collides(
            (tick.before.x, tick.before.y), (tick.after.x, tick.after.y), self.radius_m)


class GoalReached:
    """The vehicle's centre came within ``tolerance_m`` of the goal."""

    outcome = "reached"

    def __init__(self, tolerance_m: float) -> None:
        self.tolerance_m = tolerance_m

    def reset(self, state: VehicleState, goal: tuple[float, float]) -> None:
        """Nothing to remember."""

    def check(self, tick: Tick) -> bool:
        return tick.goal_distance_m <= self.tolerance_m


class Progress:
    """Trapped: the vehicle has not come ``progress_m`` closer to the goal than its best
    so far for ``window_ticks`` ticks."""

    outcome = "trapped"

    def __init__(self, progress_m: float, window_ticks: int) -> None:
        self.progress_m = progress_m
        self.window_ticks = window_ticks
        self.best_m = math.inf
        self.last_tick = 0

    def reset(self, state: VehicleState, goal: tuple[float, float]) -> None:
        self.best_m = detmath.hypot(goal[0] - state.x, goal[1] - state.y)
        self.last_tick = 0

    def check(self, tick: Tick) -> bool:
        distance = tick.goal_distance_m
        if distance < self.best_m - self.progress_m:
            self.best_m = distance
            self.last_tick = tick.index
            return False
        return tick.index - self.last_tick >= self.window_ticks


class TimeLimit:
    """The episode has run for ``max_ticks`` ticks (outcome ``timeout``)."""

    outcome = "timeout"

    def __init__(self, max_ticks: int) -> None:
        self.max_ticks = max_ticks

    def reset(self, state: VehicleState, goal: tuple[float, float]) -> None:
        """Nothing to remember."""

    def check(self, tick: Tick) -> bool:
        return tick.index >= self.max_ticks


def standard_conditions(world, config) -> list[EndCondition]:
    """Collision, goal, progress and time limit from ``config`` (vehicle radius, goal
    tolerance, progress distance and window, time limit), in that order."""
    sim = config.sim
    dt = sim.physics_dt_s
    return [Collision(world, config.vehicle.radius_m), GoalReached(sim.goal_tolerance_m),
            Progress(sim.progress_m, math.ceil(sim.trapped_time_s / dt)),
            TimeLimit(math.ceil(sim.time_limit_s / dt))]


class Failsafe:
    """End condition: the monitor has landed the vehicle in place (outcome ``failsafe``)."""

    outcome = "failsafe"

    def __init__(self, monitor) -> None:
        self.monitor = monitor

    def reset(self, state: VehicleState, goal: tuple[float, float]) -> None:
        """Nothing to remember (the monitor is reset by the simulator)."""

    def check(self, tick) -> bool:
        return self.monitor.landed and tick.after.speed <= 0.05
