"""Mapping quality along a fixed route: fly a world's survey waypoints, score the map.

The route is flown by ``RouteFollower``, a waypoint follower that ignores the map, so the
measured quality belongs to the sonar model and the voting / de-voting of chapter 3 alone.
"""

from __future__ import annotations

import numpy as np

from sonarnav.config import Config
from sonarnav.mapping.certainty import MapQuality, map_quality
from sonarnav.planning.base import Decision, Observation, cruise_speed
from sonarnav.sim import Episode, run_episode
from sonarnav.types import Command


class RouteFollower:
    """Planner that flies through fixed waypoints (m), blind to the certainty grid.

    The current waypoint is dropped once the vehicle is within ``reach_m`` of it; the
    command heads straight at the next one at ``cruise_speed``.
    """

    name = "route"

    def __init__(self, waypoints, config: Config, reach_m: float = 0.4) -> None:
        if len(waypoints) == 0:
            raise ValueError("RouteFollower needs at least one waypoint")
        self.waypoints = [(float(x), float(y)) for x, y in waypoints]
        self.max_speed = config.vehicle.max_speed_mps
        self.reach_m = reach_m
        self.index = 0

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Back to the first waypoint (the route draws no random numbers)."""
        self.index = 0

    def decide(self, observation: Observation) -> Decision:
        pose = observation.pose
        last = len(self.waypoints) - 1
        while self.index < last and pose.distance_to(self.waypoints[self.index]) < self.reach_m:
            self.index += 1
        heading = pose.bearing_to(self.waypoints[self.index])
        return Decision(Command(heading, cruise_speed(heading, pose.yaw, self.max_speed)),
                        direction=heading, record=self.index)


def survey(world, config: Config, rng: np.random.Generator, *,
           near_m: float = 3.0) -> tuple[Episode, MapQuality]:
    """Fly ``world.route`` from ``world.start`` and score the certainty map it built.

    Precision: occupied cells within one cell of a truth obstacle; recall: truth
    obstacle-boundary cells within ``near_m`` of the flown path that were marked
    (see ``certainty.map_quality``).
    """
    if not world.route:
        raise ValueError(f"world {world.name!r} has no survey route (key 'route')")
    follower = RouteFollower(world.route, config)
    episode = run_episode(world, follower, config, rng, goal=world.route[-1], record=True)
    trace = episode.trace
    if trace is None:  # run_episode records a trace when asked to (record=True)
        raise RuntimeError("run_episode(record=True) returned no trace")
    path = np.column_stack([trace.x, trace.y])
    return episode, map_quality(episode.grid, world.obstacle_points, path, near_m=near_m)
