"""``vfh-star-global``: VFH* steering for the sub-goal of a global route on the vehicle's
own map, with a narrow-passage mode (not in the thesis; ``vfh-star`` stays the thesis's).

Its map (``grid_config``, which the simulator builds the vehicle's map with) is the
thesis's certainty grid on finer cells (``route.map_cell_m``, 0.075 m), with arc carving
(``route.map_model``) and misses that stop behind occupied cells
(``route.map_miss_shadow``): on the thesis's 0.15 m voting grid the jambs' arcs close
0.9-1.2 m doors, and a lost echo declares the room behind a wall free, so that the route
cuts through the wall's first unmapped cell.

Each decision:

1. **Route** (``planning.route``'s ``plan_route``, its state kept between plans and
   repaired by ``planning.route_incremental``): replanned every ``route.replan_s``, and
   at once when the last local decision was trapped or the sub-goal can no longer be
   seen; the previous path is favoured (hysteresis) so that it does not flip as walls appear.
   When the goal is out of reach on the current map the route heads for the reachable
   cell nearest the goal, with a cost on cells already visited.
2. **Sub-goal** (``route.carrot``): the farthest path point within ``route.carrot_m``
   that the vehicle sees; the real goal when the end of the path is in sight. The real
   goal still decides "reached" (the simulator) and the approach speed.
3. **Narrow passage**: when the path within ``route.narrow_ahead_m`` passes a gap
   (obstacles on both sides, measured across the path) narrower than 2·r_obs +
   ``route.narrow_margin_m`` — one VFH+'s enlargement by r_obs closes, or leaves a
   sector or two open in — the vehicle follows the route
   itself through it, keeping the vehicle radius plus ``route.narrow_buffer_m`` from
   mapped cells, at most ``route.narrow_speed_mps``, stopping short of anything ahead.
4. **Local planner**: VFH* (any preset) towards the sub-goal, its brake looking along
   the direction of travel as well as the commanded heading (``planner.brake_travel``),
   no faster than v_max·cos(bearing error of the sub-goal): the vehicle slows to turn
   when the route points away from its nose.

The route comes from the global planner the class names (``global_planner``, registered
in ``planning.global_planner``): ``dijkstra`` here; the sampling planners
(``planning.sampling``: ``rrt``, ``rrt-star``, …) are this class with an OMPL planner as
the global part, everything else shared.

``Decision.record`` is a ``RouteRecord``: the local planner's ``HistogramRecord`` with
the route (path, target, cost map), the sub-goal and whether the narrow mode ran.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config, GridConfig
from sonarnav.geometry import angle_diff
from sonarnav.planning.base import Decision, Observation
from sonarnav.planning.global_planner import make_global
from sonarnav.planning.motion import LOOK_STEP, braking_speed, stopping_speed
from sonarnav.planning.records import HistogramRecord
from sonarnav.planning.recovery import Recovery, RecoveryConfig
from sonarnav.planning.registry import register
from sonarnav.planning.route import (
    Route,
    RouteConfig,
    block_radius_m,
    carrot,
    narrowest_gap_m,
)
from sonarnav.planning.route_kernels import LINE_INFLATED, LINE_OCCUPIED, line_clear
from sonarnav.planning.vfh_star import VFHStarPlanner
from sonarnav.types import Command


@dataclass(frozen=True, eq=False)
class RouteRecord(HistogramRecord):
    """``HistogramRecord`` of the local VFH* decision plus the global layer's choices:
    the ``route`` (None before the first plan), the ``subgoal`` (m) handed to VFH*,
    whether the route was ``replanned`` at this decision and why (``reason``), whether
    the ``narrow`` passage mode ran, the stage of a running ``recovery`` ("" when none:
    ``planning.recovery``) and the ``recoveries`` of the episode so far."""

    route: Route | None = None
    subgoal: tuple[float, float] | None = None
    replanned: bool = False
    reason: str = ""
    narrow: bool = False
    recovery: str = ""
    recoveries: int = 0


@register("vfh-star-global", aliases=("vfh*-global",))
class GlobalVFHStarPlanner:
    """VFH* towards the sub-goal of a route planned on the vehicle's own map (module
    docstring). ``reset`` forgets the route and the visited cells."""

    name = "vfh-star-global"
    global_planner = "dijkstra"     # the global part (``planning.global_planner``)

    def __init__(self, config: Config) -> None:
        self.route_config = route = config.group(RouteConfig)
        self.config = config.replace(grid=dataclasses.replace(
            config.grid, cell_m=route.map_cell_m, miss_shadow=route.map_miss_shadow,
            model=route.map_model))
        self.local = VFHStarPlanner(self.config.replace(
            planner=dataclasses.replace(config.planner, brake_travel=True)))
        self.engine = make_global(self.global_planner, self.config,
                                  self.config.vehicle.radius_m)
        self.recovery = Recovery(config.group(RecoveryConfig), route, self.config.vehicle)
        self._inflate: dict[float, np.ndarray] = {}
        self.reset()

    @property
    def grid_config(self) -> GridConfig:
        """The map this planner flies on (``planning.base.map_config``): ``config.grid``
        with ``route.map_cell_m``, ``route.map_miss_shadow`` and ``route.map_model``."""
        return self.config.grid

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the route, the visits and the local planner's state."""
        self.local.reset(rng)
        self.engine.reset(rng)
        self.recovery.reset()
        self.route: Route | None = None
        self._trapped = False
        self._look_until = -1.0
        self._commanded = 0.0      # the speed of the last command (m/s)

    def decide(self, observation: Observation) -> Decision:
        """Replan if due, pick the sub-goal, and let VFH* steer for it."""
        grid, pose = observation.grid, observation.pose
        self.engine.visit(grid, pose.x, pose.y)
        self.recovery.observe(pose.x, pose.y, observation.t_s, speed=self._commanded,
                              resting=observation.t_s < self._look_until)
        begun = self.recovery.count
        recovering, recovered = self.recovery.command(
            observation, self.engine, self.local.active_window(grid.geometry.resolution))
        begun = self.recovery.count > begun
        reason, subgoal = self._replan_reason(observation)
        if recovered and not reason:
            reason = "recovered"
        if reason:
            # plan_route(grid, …, previous=self.route, visits=self.visits), repaired; the
            # old route is let go first, so that its cost map need not be copied
            self.route = None
            self.route = self.engine.plan(grid, pose.xy, observation.goal, observation.t_s,
                                          yaw=pose.yaw)
            subgoal = self._subgoal(observation)
        assert self.route is not None and subgoal is not None
        narrow = self._narrow_ahead(grid)
        decision = self.local.decide(dataclasses.replace(observation, goal=subgoal))
        self._trapped = decision.trapped and not narrow
        command = (self._look_again(observation) or self._final_approach(observation)
                   or (self._follow_path(observation) if narrow else None)
                   or decision.command)
        limit = self._route_speed(pose, subgoal)
        if command.speed > limit:
            command = Command(command.heading, limit)
        if recovering is not None:     # backing away from the route: not its limit
            command = recovering
        self._commanded = command.speed
        record = decision.record
        if isinstance(record, HistogramRecord):
            record = RouteRecord(**{f.name: getattr(record, f.name)
                                    for f in dataclasses.fields(HistogramRecord)},
                                 route=self.route, subgoal=subgoal, replanned=bool(reason),
                                 reason=reason, narrow=narrow,
                                 recovery=self.recovery.stage if recovering else "",
                                 recoveries=self.recovery.count)
        return dataclasses.replace(decision, command=command, record=record, recovery=begun)

    def _subgoal(self, observation: Observation) -> tuple[float, float]:
        """``route.carrot``, pushed out to ``route.carrot_min_m`` along its bearing when it
        is nearer and not the goal itself (VFH* slows down for a near goal)."""
        assert self.route is not None
        pose, goal = observation.pose, observation.goal
        x, y = carrot(self.route, observation.grid, pose.xy, goal, self.route_config.carrot_m)
        distance = detmath.hypot(x - pose.x, y - pose.y)
        reach = self.route_config.carrot_min_m
        if (x, y) == (float(goal[0]), float(goal[1])) or distance >= reach or distance == 0:
            return x, y
        return pose.x + (x - pose.x) * reach / distance, pose.y + (y - pose.y) * reach / distance

    def _look_again(self, observation: Observation) -> Command | None:
        """With the goal out of reach on the map, at the reachable cell nearest it: yaw in
        place for ``route.look_s`` (the panning sonar then sweeps all round) before the
        next plan, which the visits there steer elsewhere. None when not looking."""
        route, pose, t = self.route, observation.pose, observation.t_s
        assert route is not None
        if t < self._look_until:
            return Command(pose.yaw + LOOK_STEP, 0.0)
        if route.reachable or pose.distance_to(route.target) > 0.5:
            return None
        self._look_until = t + self.route_config.look_s
        return Command(pose.yaw + LOOK_STEP, 0.0)

    def _follow_path(self, observation: Observation) -> Command:
        """Through a narrow gap: fly along the route, for the point ``route.carrot_min_m``
        / 4 ahead of the path point nearest the vehicle, at no more than
        ``route.narrow_speed_mps``·cos(heading error) (it turns first), and no faster
        than stops short of the first cell not declared free within the vehicle radius
        plus ``route.narrow_buffer_m`` of the line ahead or of the nose (the enlargement
        by r_obs would close the gap)."""
        assert self.route is not None
        pose, grid = observation.pose, observation.grid
        path = self.route.path
        nearest = int(np.argmin(detmath.hypot_array(path[:, 0] - pose.x, path[:, 1] - pose.y)))
        along = np.cumsum(detmath.hypot_array(*np.diff(path[nearest:], axis=0).T))
        ahead = int(np.searchsorted(along, 0.25 * self.route_config.carrot_min_m))
        x, y = path[min(nearest + ahead + 1, len(path) - 1)]
        heading = pose.bearing_to((float(x), float(y)))
        table = self.local.active_window(grid.geometry.resolution)
        v, route = self.config.vehicle, self.route_config
        reach = v.radius_m + route.narrow_buffer_m
        # the vehicle flies along its nose while it turns: both lines must be free
        brake = braking_speed(grid, table, pose, (heading, pose.yaw), reach,
                              unknown_blocks=True, max_accel=v.max_accel_mps2,
                              period_s=observation.period_s)
        error = abs(angle_diff(heading, pose.yaw))
        return Command(heading, min(route.narrow_speed_mps * max(detmath.cos(error), 0.0),
                                    brake))

    def _route_speed(self, pose, subgoal: tuple[float, float]) -> float:
        """Speed limit (m/s) v_max·cos e for a sub-goal at bearing error e off the nose, at
        least ``route.narrow_speed_mps`` / 4: flying on at speed while the route points
        elsewhere widens the turn (the masked histogram of 4.18) and carries the vehicle
        away from it."""
        error = abs(angle_diff(pose.bearing_to(subgoal), pose.yaw))
        v = self.config.vehicle.max_speed_mps
        return max(v * detmath.cos(error), 0.25 * self.route_config.narrow_speed_mps)

    def _final_approach(self, observation: Observation) -> Command | None:
        """Within ``route.final_m`` of the goal and in sight of it across the occupied cells
        inflated by the vehicle radius: a command straight at it, at a speed that stops
        short of the first occupied cell on the way (None otherwise). VFH+'s enlargement
        by r_obs can block every direction to a goal that lies near a wall."""
        pose, goal, grid = observation.pose, observation.goal, observation.grid
        distance = pose.distance_to(goal)
        if distance > self.route_config.final_m:
            return None
        g = grid.geometry
        # line_open across clearance_field(grid.occupied) <= block radius, cell by cell
        if not line_clear(LINE_INFLATED, pose.x, pose.y, float(goal[0]), float(goal[1]),
                          self._no_cost, grid.counts, grid.explored, grid.echoed,
                          grid.config.threshold, 0, self._inflation(g.resolution),
                          g.origin_x, g.origin_y, g.resolution):
            return None
        v = self.config.vehicle
        speed = min(self.route_config.narrow_speed_mps,
                    stopping_speed(distance, v.max_accel_mps2, observation.period_s))
        return Command(pose.bearing_to(goal), speed)

    def _replan_reason(self, observation: Observation
                       ) -> tuple[str, tuple[float, float] | None]:
        """Why the route is replanned now ("" if it is kept), and the kept route's
        sub-goal when it was looked at (None otherwise)."""
        route = self.route
        if route is None:
            return "first", None
        if self._trapped:
            return "trapped", None
        if 0 <= self._look_until <= observation.t_s:
            self._look_until = -1.0
            return "looked", None
        if observation.t_s - route.t_s >= self.route_config.replan_s - 1e-9:
            return "period", None
        subgoal = self._subgoal(observation)
        if not self._subgoal_seen(observation, subgoal):
            return "sub-goal lost", subgoal
        return "", subgoal

    def _subgoal_seen(self, observation: Observation, subgoal: tuple[float, float]) -> bool:
        """True while the ``subgoal`` is still in sight: across neither the cells the last
        plan blocked nor cells occupied since."""
        assert self.route is not None
        grid, pose = observation.grid, observation.pose
        g = grid.geometry
        # line_open across ~isfinite(route.cost) | grid.occupied, cell by cell
        return bool(line_clear(LINE_OCCUPIED, pose.x, pose.y, subgoal[0], subgoal[1],
                               self.route.cost.reshape(-1), grid.counts, grid.explored,
                               grid.echoed, grid.config.threshold, 0, self._no_offsets,
                               g.origin_x, g.origin_y, g.resolution))

    def _narrow_ahead(self, grid) -> bool:
        """True when the path ahead passes a gap the enlargement would close or leave too
        few free sectors in: narrower than 2·r_obs + ``route.narrow_margin_m``."""
        assert self.route is not None
        gap = narrowest_gap_m(self.route, grid, self.route_config.narrow_ahead_m)
        return gap < 2 * self.config.r_obs_m + self.route_config.narrow_margin_m

    _no_cost = np.zeros(0)
    _no_offsets = np.zeros((0, 2), dtype=np.int64)

    def _inflation(self, resolution: float) -> np.ndarray:
        """The offsets (dx, dy) of the cells whose centre is within the blocking radius
        (``route.block_radius_m``) of a cell's centre, as ``clearance_field`` measures."""
        table = self._inflate.get(resolution)
        if table is None:
            radius = block_radius_m(self.config.vehicle.radius_m, resolution)
            reach = int(radius / resolution) + 1
            d = np.arange(-reach, reach + 1)
            dy, dx = np.meshgrid(d, d, indexing="ij")
            near = np.sqrt((dx * dx + dy * dy).astype(float)) * resolution <= radius
            table = self._inflate[resolution] = np.column_stack([dx[near], dy[near]])
        return table

    @property
    def visits(self) -> np.ndarray | None:
        """Visits per cell of the current map (1/9 on the vehicle's cell and each
        neighbour per decision), None before the first decision."""
        return self.engine.visits

    @property
    def r_obs(self) -> float:
        """r_obs of the local planner outside narrow passages (m)."""
        return self.local.r_obs

