"""Sampling-based global planners through OMPL: ``rrt``, ``rrt-connect``, ``rrt-star`` and
``informed-rrt-star``, each under the local VFH* of ``vfh-star-global`` (thesis ch. 6:
RRT "potentially more computationally efficient than the VFH* algorithm").

Each is the layered planner of ``vfh_star_global`` with an OMPL planner
(``ompl.geometric.RRT``, ``RRTConnect``, ``RRTstar``, ``InformedRRTstar``) as the
global part instead of the route's Dijkstra; ``dubins-rrt-star`` plans with RRT* in a
Dubins space (``ob.DubinsStateSpace``) whose turning radius is the thesis's r_t at full
speed, v_max / ω_max (``VehicleConfig.turn_radius_m``), starting along the vehicle's
yaw, so that its path has no corner to hover and turn at: the same map, sub-goal, narrow-passage
mode, recovery and local VFH* — only the path differs. The global part
(``SampledRoute``) plans on the vehicle's OWN map, never the truth world:

* **state validity** (``FreeSpace``, ``mapping.free_space``, the layer the route's cost
  is built on): a cell is free when it is not within ``vehicle radius + half a cell``
  of an occupied cell — the route's blocked cells exactly — nor near a place recovery
  marked tried; cells no beam has declared free are free or forbidden
  (``sampling.unknown``). A position is valid when its cell is free (``Route.cost`` is
  inf outside the free cells). OMPL checks a motion at points half a cell apart
  (``CHECK_STEP``), and ``Route.path`` holds exactly those points (in the Dubins space
  the curve every half cell), so every point of it is valid; between two of them a
  segment can clip the corner of a cell that is not free, by less than a quarter of a
  cell.
* **problem**: R² over the grid's extent (the vehicle yaws in place; SE(2) with the
  Dubins space, the goal's yaw that of the line from the start to it), from the vehicle
  to the goal within one cell; when the start (or the goal) is not valid, the nearest
  valid cell within 3 cells is the tree's start (or aim), as the route enters its path,
  and the vehicle (or the goal) is joined to it unchecked. With no
  solution the blocking radius is relaxed to the vehicle radius (a smeared door), and
  then the best approximate solution is taken: ``Route.reachable`` False, its end the
  target, where ``vfh-star-global`` looks round and replans.
* **budget**: ``sampling.iterations`` planner iterations per plan
  (``sampling.dubins_iterations`` in the Dubins space), not seconds — a time budget
  would make every replay differ. RRT and RRT-Connect stop at the first
  solution; RRT* and Informed RRT* use the whole budget to shorten it. The path is
  shortcut (``og.PathSimplifier.ropeShortcutPath``) when ``sampling.simplify``; if the
  shortcut's points are not all valid (its own motion checks can miss a cell), the
  tree's path is taken instead.
* **reuse**: the previous path is kept while the part of it ahead of the vehicle stays
  valid and the vehicle stays within ``sampling.keep_m`` of it; the planner is asked
  again only then (or when recovery marked a place tried, or the goal moved).
* **determinism**: OMPL seeds each of its random generators from one process-wide
  generator when it is made. Before each plan that generator is reseeded from the
  episode's ``rng`` (``ompl.util.RNG.setSeed``) and every OMPL object — space, space
  information, problem, planner, simplifier — is made afresh, in the same order, so the
  same episode plans the same paths in any process, executor and number of workers.
  No OMPL object outlives a plan (nanobind reports objects still alive at exit as
  "leaked" on stderr).
* **logging**: OMPL's messages go to the logger of this module (its errors and warnings
  at INFO, the rest at DEBUG), never to stderr: silent unless a user turns that logger
  on. The message that reseeding causes every plan is dropped.

OMPL is an optional extra (``pip install 'sonarnav[rrt]'``): building one of these
planners without it is a one-line ``MissingDependency`` error naming the planner and the
command. Importing this module never imports OMPL.
"""

from __future__ import annotations

import atexit
import functools
import itertools
import logging
import os
import tempfile
from dataclasses import dataclass
from types import ModuleType
from typing import Any, ClassVar, NamedTuple

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config, check_ranges, param, register_group
from sonarnav.mapping.free_space import FreeSpace
from sonarnav.planning.global_planner import register_global
from sonarnav.planning.registry import register
from sonarnav.planning.route import Route, RouteConfig, block_radius_m, clip_cell
from sonarnav.planning.route_incremental import ENTRY_OFFSETS
from sonarnav.planning.vfh_star_global import GlobalVFHStarPlanner

LOG = logging.getLogger(__name__)
UNKNOWN_CELLS = ("free", "forbidden")
OMPL_PLANNERS = {              # name: OMPL planner, in a Dubins space
    "rrt": ("RRT", False), "rrt-connect": ("RRTConnect", False),
    "rrt-star": ("RRTstar", False), "informed-rrt-star": ("InformedRRTstar", False),
    "dubins-rrt-star": ("RRTstar", True)}
INSTALL = "pip install 'sonarnav[rrt]'"
RESEED_MESSAGE = "Random number generation already started"
SEED_MAX = 2**31 - 1      # OMPL's seeds are 32-bit; 0 is refused
CHECK_STEP = 0.5          # cells: motions are checked at points this far apart


@register_group("sampling", stored_default=False)
@dataclass(frozen=True)
class SamplingConfig:
    """The OMPL global planners of ``rrt``, ``rrt-connect``, ``rrt-star`` and
    ``informed-rrt-star`` (``planning.sampling``). Not used by the thesis's planners."""

    iterations: int = param(3000, "", "planner iterations per plan (a budget of work, not "
                            "of time, so that replays hold)", 10, 10**7)
    dubins_iterations: int = param(500, "", "the same for dubins-rrt-star (each motion "
                                   "check follows a curve: about 10x the work)", 10, 10**7)
    unknown: str = param("free", "", "cells no beam has declared free: free (plan "
                         "through them, replan as walls appear) or forbidden",
                         choices=UNKNOWN_CELLS)
    range_m: float = param(0.0, "m", "longest step of the tree (0: OMPL's default, a "
                           "fifth of the map's diagonal)", 0, 1e3)
    simplify: bool = param(True, "", "shortcut the path (og.PathSimplifier.ropeShortcutPath)")
    keep_m: float = param(0.5, "m", "keep the previous path while still valid and the "
                          "vehicle within this of it", 0, 100)

    def __post_init__(self) -> None:
        check_ranges(self)


class MissingDependency(ValueError):
    """An optional dependency is not installed (one line: what needs it and how to
    install it)."""


class Ompl(NamedTuple):
    """OMPL's modules, and the bridge of its output into ``LOG``."""

    base: Any
    geometric: Any
    util: Any
    log: _OmplLog


@functools.cache
def ompl() -> Ompl:
    """OMPL, imported once per process with its output routed to ``LOG`` (module
    docstring); ``MissingDependency`` if OMPL is not installed."""
    try:
        from ompl import base, geometric, util
    except ImportError:
        raise MissingDependency(f"the sampling planners ({', '.join(OMPL_PLANNERS)}) need "
                                f"OMPL, an optional extra: {INSTALL}") from None
    return Ompl(base, geometric, util, _OmplLog(util))


class _OmplLog:
    """OMPL's output handler writes to a file nobody else sees (unlinked at once), read
    into ``LOG`` after each plan; at exit OMPL's own handler is restored first, so that
    no OMPL object is left for nanobind's leak report."""

    LEVELS: ClassVar[dict[str, int]] = {"Error:": logging.INFO, "Warning:": logging.INFO,
                                        "Info:": logging.DEBUG, "Debug:": logging.DEBUG}

    def __init__(self, util: ModuleType) -> None:
        fd, path = tempfile.mkstemp(prefix="sonarnav-ompl-", suffix=".log")
        try:
            self.reader = os.fdopen(fd, "r", encoding="utf-8", errors="replace")
            self.handler = util.OutputHandlerFile(path)
        finally:
            os.unlink(path)
        self.util = util
        util.useOutputHandler(self.handler)
        util.setLogLevel(util.LOG_INFO)
        atexit.register(self.close)

    def flush(self) -> None:
        """Log what OMPL wrote since the last flush."""
        text = self.reader.read()
        for message in text.split("\n") if text else ():
            head = message.split(maxsplit=1)
            if not head or RESEED_MESSAGE in message or message.startswith(" "):
                continue
            LOG.log(self.LEVELS.get(head[0], logging.DEBUG), "OMPL: %s", message)

    def close(self) -> None:
        self.flush()
        self.util.restorePreviousOutputHandler()
        del self.handler
        self.reader.close()


def _densify(points: np.ndarray, step_m: float) -> np.ndarray:
    """The polyline ``points`` (N, 2) with points added so that none are farther apart
    than ``step_m`` (m): each segment cut into ceil(length / ``step_m``) equal parts."""
    out = [points[:1]]
    for a, b in itertools.pairwise(points):
        n = max(1, int(np.ceil(detmath.hypot(*(b - a)) / step_m)))
        t = (np.arange(1, n + 1) / n)[:, None]
        out.append(a + t * (b - a))
    return np.concatenate(out)


class SampledRoute:
    """A global planner (``planning.global_planner.GlobalPlanner``) whose path comes from
    the OMPL planner ``ompl_name`` (module docstring)."""

    visits = None     # no memory of visits: the tree is drawn afresh

    def __init__(self, route: RouteConfig, sampling: SamplingConfig, radius_m: float,
                 ompl_name: str, turn_radius_m: float = 0.0) -> None:
        self.ompl = ompl()
        self.route, self.sampling, self.radius_m = route, sampling, radius_m
        self.ompl_name, self.turn_radius_m = ompl_name, turn_radius_m
        self.reset()

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the map layer, the previous path and the tried places; ``rng`` seeds
        every plan of the episode (``default_rng(0)`` without one)."""
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.space: FreeSpace | None = None
        self._mark: np.ndarray | None = None
        self._changed: np.ndarray | None = None
        self._stamp = 0
        self.tried: list[tuple[float, float, float]] = []
        self.previous: Route | None = None
        self._goal: tuple[float, float] | None = None
        self.stats = {"plans": 0, "solves": 0, "kept": 0}

    def visit(self, grid, x: float, y: float) -> None:
        """Nothing: the planner keeps no visits."""

    def mark_tried(self, grid, x: float, y: float, radius_m: float, visits: float) -> None:
        """The disc of ``radius_m`` (m) round ``(x, y)`` is invalid from now on (for this
        episode): a place the vehicle could not pass."""
        self.tried.append((x, y, radius_m))
        self.previous = None

    # ------------------------------------------------------------ the map

    def _sync(self, grid) -> None:
        """Bring the free-space layer up to date with ``grid`` (built afresh for a grid
        of another lineage or shape)."""
        g = grid.geometry
        if self.space is None or not self.space.follows(grid):
            reach = int(np.ceil(block_radius_m(self.radius_m, g.resolution) / g.resolution))
            self.space = FreeSpace(grid, reach + 1, 1)
            self._mark = np.zeros(g.width * g.height, dtype=np.int32)
            self._changed = np.empty(g.width * g.height, dtype=np.int32)
            return
        assert self._mark is not None and self._changed is not None
        self._stamp += 1
        self.space.sync(grid, self._mark, self._stamp, self._changed, 0)

    def _free(self, g, block_m: float) -> np.ndarray:
        """Boolean ``[iy, ix]``: the cells the vehicle's centre may be in, with occupied
        cells blocking within ``block_m`` (m)."""
        assert self.space is not None
        free = ~self.space.blocked(block_m)
        if self.sampling.unknown == "forbidden":
            free &= ~self.space.undeclared()
        if self.tried:
            xs, ys = g.cell_to_world(np.arange(g.width), np.arange(g.height))
            for x, y, r in self.tried:
                free &= detmath.hypot_array(xs[None, :] - x, ys[:, None] - y) > r
        return free

    # ------------------------------------------------------------ planning

    def plan(self, grid, start_xy, goal, t_s: float, yaw: float = 0.0) -> Route:
        """The route from ``start_xy`` (m; the vehicle's ``yaw``, rad, starts a Dubins
        path) towards ``goal`` (class docstring)."""
        self.stats["plans"] += 1
        g = grid.geometry
        goal = (float(goal[0]), float(goal[1]))
        if goal != self._goal:
            self.previous, self._goal = None, goal
        self._sync(grid)
        radii = ((False, block_radius_m(self.radius_m, g.resolution)), (True, self.radius_m))
        if self.previous is not None:
            free = self._free(g, radii[self.previous.relaxed][1])
            kept = self._kept(g, free, start_xy, t_s)
            if kept is not None:
                self.stats["kept"] += 1
                return kept
        route = None
        for relaxed, radius in radii:
            route = self._solve(g, self._free(g, radius), start_xy, yaw, goal, relaxed, t_s)
            if route.reachable:
                break
        assert route is not None
        self.previous = route if route.reachable else None
        return route

    def _kept(self, g, free: np.ndarray, start_xy, t_s: float) -> Route | None:
        """The previous route from its point nearest the vehicle on, if every point of
        it from there is in a ``free`` cell (blocked with the radius it was planned
        with) and that point within ``sampling.keep_m``; else None."""
        previous = self.previous
        assert previous is not None
        path = previous.path
        d = detmath.hypot_array(path[:, 0] - start_xy[0], path[:, 1] - start_xy[1])
        nearest = int(np.argmin(d))
        if d[nearest] > self.sampling.keep_m:
            return None
        ahead = path[nearest:]
        ix, iy = g.world_to_cell(ahead[:, 0], ahead[:, 1])
        ix, iy = np.atleast_1d(ix), np.atleast_1d(iy)
        if not (g.contains_cell(ix, iy).all() and free[iy, ix].all()):
            return None
        return Route(ahead, previous.target, True, previous.relaxed,
                     np.where(free, 1.0, np.inf), t_s)

    @staticmethod
    def _nearest_valid(g, valid: np.ndarray, xy) -> tuple[float, float] | None:
        """``xy`` (m) if its cell is valid, else the centre of the nearest valid cell
        within 3 cells (as the route enters its path; None if none)."""
        sx, sy = clip_cell(g, *xy)
        for dx, dy, _ in ENTRY_OFFSETS:
            x, y = sx + dx, sy + dy
            if 0 <= x < g.width and 0 <= y < g.height and valid[y, x]:
                if dx == 0 and dy == 0:
                    return float(xy[0]), float(xy[1])
                cx, cy = g.cell_to_world(x, y)
                return float(cx), float(cy)
        return None

    def _space(self, g):
        """The state space over the grid's extent: R², or a Dubins space of turning
        radius ``turn_radius_m`` (SE(2) states: position and yaw)."""
        ob = self.ompl.base
        if self.turn_radius_m > 0:
            space = ob.DubinsStateSpace(self.turn_radius_m)
        else:
            space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, g.origin_x)
        bounds.setHigh(0, g.origin_x + g.width * g.resolution)
        bounds.setLow(1, g.origin_y)
        bounds.setHigh(1, g.origin_y + g.height * g.resolution)
        space.setBounds(bounds)
        return space

    def _state(self, space, xy, yaw: float):
        state = space.allocState()
        if self.turn_radius_m > 0:
            state.setXY(xy[0], xy[1])
            state.setYaw(yaw)
        else:
            state[0], state[1] = xy
        return state

    def _points(self, path) -> np.ndarray:
        """The points (N, 2, m) of an OMPL path that its motion checks look at
        (``PathGeometric.interpolate()``: the states a discrete motion validator checks,
        along the curves in a Dubins space)."""
        path.interpolate()
        states = [path.getState(i) for i in range(path.getStateCount())]
        if self.turn_radius_m > 0:
            return np.array([(s.getX(), s.getY()) for s in states]).reshape(-1, 2)
        return np.array([(s[0], s[1]) for s in states]).reshape(-1, 2)

    def _solve(self, g, free: np.ndarray, start_xy, yaw: float, goal, relaxed: bool,
               t_s: float) -> Route:
        """One OMPL plan on the ``free`` cells (every OMPL object made here and let
        go)."""
        ob, og, ou = self.ompl.base, self.ompl.geometric, self.ompl.util
        cost = np.where(free, 1.0, np.inf)
        here = (float(start_xy[0]), float(start_xy[1]))
        start = self._nearest_valid(g, free, start_xy)
        aim = self._nearest_valid(g, free, goal) or goal
        if start is None:                     # shut in: stay (vfh-star-global looks round)
            return Route(np.array([here]), here, False, relaxed, cost, t_s)
        self.stats["solves"] += 1
        ou.RNG.setSeed(int(self.rng.integers(1, SEED_MAX)))
        res, x0, y0, w, h = g.resolution, g.origin_x, g.origin_y, g.width, g.height
        space = self._space(g)
        si = ob.SpaceInformation(space)
        flat = free.reshape(-1)
        dubins = self.turn_radius_m > 0

        def is_valid(state) -> bool:
            x, y = (state.getX(), state.getY()) if dubins else (state[0], state[1])
            ix, iy = int((x - x0) // res), int((y - y0) // res)
            return 0 <= ix < w and 0 <= iy < h and bool(flat[iy * w + ix])

        si.setStateValidityChecker(is_valid)
        si.setStateValidityCheckingResolution(CHECK_STEP * res / space.getMaximumExtent())
        si.setup()
        problem = ob.ProblemDefinition(si)
        # the goal's yaw (a Dubins space has one): that of the line from the start
        a = self._state(space, start, yaw)
        b = self._state(space, aim, detmath.atan2(aim[1] - start[1], aim[0] - start[0]))
        problem.setStartAndGoalStates(a, b, res)
        problem.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = getattr(og, self.ompl_name)(si)
        if self.sampling.range_m > 0 and hasattr(planner, "setRange"):
            planner.setRange(self.sampling.range_m)
        planner.setProblemDefinition(problem)
        planner.setup()
        budget = [self.sampling.dubins_iterations if dubins else self.sampling.iterations]

        def spent() -> bool:
            budget[0] -= 1
            return budget[0] < 0

        planner.solve(ob.PlannerTerminationCondition(spent))
        exact = problem.hasExactSolution()
        tries = []
        if problem.hasSolution():
            path = problem.getSolutionPath()
            tree = og.PathGeometric(path)
            if self.sampling.simplify:
                og.PathSimplifier(si).ropeShortcutPath(path)
                tries.append(self._points(path))
            tries.append(self._points(tree))
            del path, tree
        del planner, problem, si, space, a, b
        self.ompl.log.flush()
        if not tries:
            return Route(np.array([here]), here, False, relaxed, cost, t_s)
        dense = tries[-1]           # the tree's path: every motion of it checked by OMPL
        for points in tries[:-1]:
            ix, iy = g.world_to_cell(points[:, 0], points[:, 1])
            # the shortcut's own motion checks can miss a cell: then the tree's path
            if free[np.atleast_1d(iy), np.atleast_1d(ix)].all():
                dense = points
        if start != here:
            dense = np.vstack([_densify(np.array([here, start]), CHECK_STEP * res), dense[1:]])
        if exact and tuple(dense[-1]) != goal:     # within a cell of aim, unchecked
            dense = np.vstack([dense, _densify(np.array([dense[-1], goal]),
                                               CHECK_STEP * res)[1:]])
        target = goal if exact else (float(dense[-1, 0]), float(dense[-1, 1]))
        return Route(dense, target, bool(exact), relaxed, cost, t_s)


def _sampled(ompl_name: str, dubins: bool):
    def factory(config: Config, radius_m: float) -> SampledRoute:
        turn = config.vehicle.turn_radius_m(config.vehicle.max_speed_mps) if dubins else 0.0
        return SampledRoute(config.group(RouteConfig), config.group(SamplingConfig),
                            radius_m, ompl_name, turn)
    return factory


for _name, (_ompl_name, _dubins) in OMPL_PLANNERS.items():
    register_global(_name)(_sampled(_ompl_name, _dubins))


@register("rrt")
class RRTPlanner(GlobalVFHStarPlanner):
    """OMPL's RRT (LaValle 1998) as the global planner under local VFH*
    (``planning.sampling``; needs the ``rrt`` extra)."""

    global_planner = "rrt"


@register("rrt-connect")
class RRTConnectPlanner(GlobalVFHStarPlanner):
    """OMPL's RRT-Connect (Kuffner & LaValle 2000) as the global planner under local VFH*
    (``planning.sampling``; needs the ``rrt`` extra)."""

    global_planner = "rrt-connect"


@register("rrt-star")
class RRTStarPlanner(GlobalVFHStarPlanner):
    """OMPL's RRT* (Karaman & Frazzoli 2011), the path shortened for the whole iteration
    budget, as the global planner under local VFH* (``planning.sampling``; needs the
    ``rrt`` extra)."""

    global_planner = "rrt-star"


@register("informed-rrt-star")
class InformedRRTStarPlanner(GlobalVFHStarPlanner):
    """OMPL's Informed RRT* (Gammell et al. 2014): RRT* sampling only where a shorter
    path can lie once one is found, as the global planner under local VFH*
    (``planning.sampling``; needs the ``rrt`` extra)."""

    global_planner = "informed-rrt-star"


@register("dubins-rrt-star")
class DubinsRRTStarPlanner(GlobalVFHStarPlanner):
    """OMPL's RRT* in a Dubins space whose turning radius is the thesis's r_t at full
    speed (v_max / ω_max), so that the path can be flown without stopping to turn, as
    the global planner under local VFH* (``planning.sampling``; needs the ``rrt``
    extra)."""

    global_planner = "dubins-rrt-star"
