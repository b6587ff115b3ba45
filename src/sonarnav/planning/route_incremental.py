"""``route.plan_route``, kept between plans: the route of ``vfh-star-global`` repaired
instead of recomputed.

``IncrementalRoute.plan`` returns the route ``plan_route`` would return for the same
grid, start, goal, previous route and visits — the same cost map, cost-to-go and path
(``tests/test_route_incremental.py`` replays recorded flights against it) — but keeps
everything between plans and redoes only what the cells that changed since the last
plan touch:

1. **what changed and clearance** (the free-space layer, ``mapping.free_space``): the
   cells whose status (occupied, undeclared) flipped, read from the change-tracking
   tiles the certainty grid's kernels stamp, and two truncated distance fields — to the
   nearest occupied cell, and to the nearest undeclared cell that is not occupied —
   exact up to the vehicle radius plus the soft margin (about 14 cells of 0.075 m) and
   updated around each flipped cell only (the soft cost needs no more); then the cells
   the vehicle visited, and the cells that came near, or left, the previous path (a
   stencil of the path, no whole-grid dilation);
2. **cost-to-go inputs**: the visits and the previous-path mark;
3. **cost** (``route_kernels.cell_cost``): recomputed at the cells whose inputs changed;
4. **cost-to-go**: D* Lite from the goal towards the vehicle's cell, compiled, with an
   index-array binary heap (``route_kernels``), repaired at the cells whose cost changed;
   the path is ``descend`` over its cost-to-go, as in ``plan_route``.

The relaxed cost map (blocking within the vehicle radius only) has its own search, built
the first time the goal is out of reach and then kept up to date only when used. When
the goal stays out of reach even then, an A* from the vehicle's cell finds the reachable
cell nearest the goal (ring by ring round the goal, then verified), and ``plan_route``'s
fall-backs follow as there.

Only readings applied through ``CertaintyGrid.update`` are seen (or a ``touch`` after
writing the arrays directly); a grid of another lineage or shape, or another goal
cell, starts afresh. The cost map a ``Route`` carries is never changed afterwards: it is
copied before a repair only while the route is still referenced.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.mapping.distance import append_unmarked
from sonarnav.mapping.free_space import FreeSpace
from sonarnav.planning import route_kernels as rk
from sonarnav.planning.global_planner import register_global
from sonarnav.planning.route import (
    Route,
    RouteConfig,
    block_radius_m,
    clip_cell,
    hysteresis_path,
    route_of,
)

ENTRY_REACH = 3           # cells: plan_route enters the route from a cell this near
FLOOD_BUDGET = 8_000      # cells: a part of the grid this small is flooded, not searched
SEARCH_BUDGET = 4_000     # expansions towards a cell before its part of the grid is flooded
HEURISTIC_SHRINK = 1.0 - 1e-9


def _entry_offsets(reach: int = ENTRY_REACH) -> np.ndarray:
    """``plan_route``'s order of the cells near a blocked start: by squared distance,
    then row by row (``numpy.nonzero``'s order, as ``_entry_cell`` takes the first)."""
    d = np.arange(-reach, reach + 1)
    dy, dx = np.meshgrid(d, d, indexing="ij")
    table = np.column_stack([dx.ravel(), dy.ravel(), (dx * dx + dy * dy).ravel()])
    order = np.lexsort((table[:, 0], table[:, 1], table[:, 2]))
    return table[order]


ENTRY_OFFSETS = _entry_offsets()


class _Search:
    """One cost map (blocking radius ``block_m``) and its D* Lite from the goal."""

    def __init__(self, engine: IncrementalRoute, block_m: float) -> None:
        self.block_m = block_m
        n, w = engine.n, engine.width
        self.params = engine.cost_params(block_m)
        self.cost = np.empty(n)
        space = engine.space
        assert space is not None
        rk.all_costs(self.cost, space.occupied_d2, space.unknown_d2, space.status,
                     engine.visits_flat, engine.previous, self.params)
        self.g = np.empty(n)
        self.rhs = np.empty(n)
        self.keys = np.empty((n, 2))
        self.cells = np.empty(n, dtype=np.int32)
        self.slot = np.empty(n, dtype=np.int32)
        self.meta = np.zeros(4, dtype=np.int64)
        self.fmeta = np.array([0.0, engine.heuristic_scale])
        self.mark = np.zeros(n, dtype=np.int32)
        self.stamp = 0
        self.changed = np.empty(n, dtype=np.int32)
        self.old = np.empty(n)
        self.dirty = np.zeros(n, dtype=bool)
        self.published: weakref.ref | None = None
        rk.dstar_reset(self.g, self.rhs, self.keys, self.cells, self.slot, self.meta,
                       self.fmeta, engine.goal_cell, engine.start_cell, w)

    def writable(self) -> None:
        """Copy the cost map first if a route still holds it (routes never change)."""
        if self.published is not None and self.published() is not None:
            self.cost = self.cost.copy()
        self.published = None

    def costs_changed(self, engine: IncrementalRoute, cells: np.ndarray, target: int) -> None:
        """Recompute the cost of ``cells`` and take the changes into the search (towards
        ``target``); no cell is expanded yet."""
        if not len(cells):
            return
        self.writable()
        space = engine.space
        assert space is not None
        n = rk.update_costs(self.cost, cells, space.occupied_d2, space.unknown_d2,
                            space.status, engine.visits_flat, engine.previous, self.params,
                            self.changed, self.old)
        engine.last["cost_changed"] += n
        if n:
            rk.dstar_retarget(self.meta, self.fmeta, target, engine.width)
            self.stamp += 1
            rk.dstar_repair(self.cost, self.g, self.rhs, self.keys, self.cells, self.slot,
                            self.meta, self.fmeta, engine.width, engine.height,
                            engine.resolution, self.changed, self.old, n, self.mark,
                            self.stamp, engine.scratch, 0, False)

    def catch_up(self, engine: IncrementalRoute, target: int) -> None:
        """Apply the changes marked ``dirty`` while this search was not in use."""
        if self.dirty.any():
            cells = np.flatnonzero(self.dirty).astype(np.int32)
            self.dirty[:] = False
            self.costs_changed(engine, cells, target)

    def towards(self, engine: IncrementalRoute, target: int, *, until_empty=False,
                budget: int = -1) -> bool:
        """Search towards flat cell ``target`` until it is reached (or, ``until_empty``,
        the whole field is known); with a ``budget`` of expansions, False if that ran out
        first (the search can go on later). ``g[target]`` is then its cost-to-go."""
        rk.dstar_retarget(self.meta, self.fmeta, target, engine.width)
        return bool(rk.dstar_repair(self.cost, self.g, self.rhs, self.keys, self.cells,
                                    self.slot, self.meta, self.fmeta, engine.width,
                                    engine.height, engine.resolution, self.changed,
                                    self.old, 0, self.mark, self.stamp, engine.scratch,
                                    budget if budget >= 0 else 1 << 62, until_empty))

    @property
    def expanded(self) -> int:
        """Cells taken from the heap so far (the search's work)."""
        return int(self.meta[rk.EXPANDED])


class IncrementalRoute:
    """``plan_route`` with its state kept between plans (module docstring).

    ``visit(grid, x, y)`` counts a visit of the vehicle (the 3 × 3 cells round its own,
    1/9 each, as ``vfh-star-global`` does); ``plan(grid, start_xy, goal, t_s)`` is
    ``plan_route(grid, start_xy, goal, route, radius_m, t_s, previous=<the last route>,
    visits=<the visits>)``. ``reset`` forgets everything. ``stats`` counts plans, full
    builds and the cells the searches took from their heaps.
    """

    def __init__(self, route: RouteConfig, radius_m: float) -> None:
        self.route, self.radius_m = route, radius_m
        self.visits: np.ndarray | None = None
        self.reset()

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the map, the searches, the previous path and the visits (``rng`` is
        not used: the search draws nothing)."""
        self.visits = None
        self._visited: list[tuple[int, int]] = []
        self.space: FreeSpace | None = None
        self._last_xy: np.ndarray | None = None     # the previous route's path (m)
        self.stats = {"plans": 0, "builds": 0}

    # ------------------------------------------------------------ inputs

    def visit(self, grid, x: float, y: float) -> None:
        """One visit of the cell containing ``(x, y)`` (m): 1/9 on it and each neighbour."""
        g = grid.geometry
        if self.visits is None or self.visits.shape != g.shape:
            self.visits = np.zeros(g.shape)
            self._visited = []
        ix, iy = g.world_to_cell(x, y)
        if g.contains_cell(ix, iy):
            self.visits[max(iy - 1, 0):iy + 2, max(ix - 1, 0):ix + 2] += 1.0 / 9.0
            self._visited.append((ix, iy))

    def mark_tried(self, grid, x: float, y: float, radius_m: float, visits: float) -> None:
        """``visits`` more visits of every cell whose centre is within ``radius_m`` (m) of
        ``(x, y)`` (m): a place the vehicle tried and could not pass."""
        g = grid.geometry
        if self.visits is None or self.visits.shape != g.shape:
            self.visits = np.zeros(g.shape)
            self._visited = []
        cx, cy = g.world_to_cell(x, y)
        reach = int(radius_m / g.resolution) + 1
        for iy in range(max(cy - reach, 0), min(cy + reach + 1, g.height)):
            for ix in range(max(cx - reach, 0), min(cx + reach + 1, g.width)):
                px, py = g.cell_to_world(ix, iy)
                if detmath.hypot(px - x, py - y) <= radius_m:
                    self.visits[iy, ix] += visits
                    self._visited.append((ix, iy))

    def cost_params(self, block_m: float) -> np.ndarray:
        """``route_kernels.COST_PARAMS`` for a blocking radius of ``block_m``."""
        r = self.route
        return np.array([self.resolution, block_m, r.soft_m, r.soft_weight, r.unknown_cost,
                         r.visit_cost, r.hysteresis])

    # ------------------------------------------------------------ state

    def _follows(self, grid, goal_cell: int) -> bool:
        return (self.space is not None and self.space.follows(grid)
                and goal_cell == self.goal_cell)

    def _build(self, grid, goal_cell: int, start_cell: int) -> None:
        """Everything from scratch for ``grid`` and the goal's cell."""
        g = grid.geometry
        self.stats["builds"] += 1
        self.height, self.width = g.shape
        self.n = g.width * g.height
        self.resolution = g.resolution
        self.origin = (g.origin_x, g.origin_y)
        self.goal_cell, self.start_cell = goal_cell, start_cell
        if self.visits is None or self.visits.shape != g.shape:
            self.visits = np.zeros(g.shape)
        self._visited = []
        self.visits_flat = self.visits.reshape(-1)
        # the cost depends on the distance to an occupied cell only below block + soft,
        # on that to an undeclared one only below soft: beyond reach cells (d² > reach²,
        # so d·h exceeds the bound by more than h/(2·reach + 1)) it is that of FAR
        soft = self.route.soft_m
        reach = math.ceil((block_radius_m(self.radius_m, g.resolution) + soft) / g.resolution)
        self.space = FreeSpace(grid, reach, math.ceil(soft / g.resolution))
        self.previous = np.zeros(self.n, dtype=np.uint8)
        self._near_path = np.empty(0, dtype=np.int32)
        self.heuristic_scale = g.resolution * min(1.0, self.route.hysteresis) * HEURISTIC_SHRINK
        self.mark = np.zeros(self.n, dtype=np.int32)
        self.stamp = 0
        self.changed = np.empty(self.n, dtype=np.int32)
        self.scratch = np.empty(self.n, dtype=np.int32)
        self.old_costs = np.empty(self.n)
        self._path = np.empty(self.n, dtype=np.int32)
        self._dist = np.empty(self.n)
        self._astar: tuple | None = None         # A*'s own heap, made when first needed
        self.seen = np.zeros(self.n, dtype=np.int32)
        self.seen_stamp = 0
        self.flood_budget = min(self.n, FLOOD_BUDGET)
        self.searches: dict[bool, _Search] = {}
        self._restencil(g)

    def _restencil(self, g) -> int:
        """Mark the cells near the previous route's path (those of it inside the grid)
        instead of those near the one before; the cells whose mark changed are in
        ``self._path[:n]``, n returned."""
        if self._last_xy is None:
            return 0
        ix, iy = g.world_to_cell(self._last_xy[:, 0], self._last_xy[:, 1])
        ix, iy = np.atleast_1d(ix), np.atleast_1d(iy)
        inside = g.contains_cell(ix, iy)
        path = (iy[inside] * g.width + ix[inside]).astype(np.int32)
        near = self.scratch
        n_near, n_moved = rk.restencil(self.previous, self._near_path, path, self.width,
                                       self.height, near, self._path, 0)
        self._near_path = near[:n_near].copy()
        self._last_xy = None
        return n_moved

    def _sync(self, grid) -> np.ndarray:
        """Bring the status, the distance fields, the previous-path mark and the visits up
        to date; the cells whose cost may have changed (flat, each once)."""
        assert self.space is not None
        self.stamp += 1
        stamp, changed = self.stamp, self.changed
        n, self.last["flips"] = self.space.sync(grid, self.mark, stamp, changed, 0)
        if self._visited:
            w, h = self.width, self.height
            centres = np.array(self._visited, dtype=np.int32)
            self._visited = []
            ix = np.clip(centres[:, :1] + np.array([[-1, 0, 1]]), 0, w - 1)
            iy = np.clip(centres[:, 1:] + np.array([[-1, 0, 1]]), 0, h - 1)
            block = (iy[:, :, None] * w + ix[:, None, :]).reshape(-1).astype(np.int32)
            n = append_unmarked(block, self.mark, stamp, changed, n)
        moved = self._restencil(grid.geometry)
        self.last["moved"] = moved
        n = append_unmarked(self._path[:moved], self.mark, stamp, changed, n)
        return changed[:n]

    def _search(self, relax: bool, start: int) -> _Search:
        """The search of the cost map (relaxed or not), built or brought up to date."""
        search = self.searches.get(relax)
        if search is None:
            block = self.radius_m if relax else block_radius_m(self.radius_m, self.resolution)
            search = self.searches[relax] = _Search(self, block)
        else:
            search.catch_up(self, start)
        return search

    # ------------------------------------------------------------ planning

    def plan(self, grid, start_xy, goal, t_s: float, yaw: float = 0.0) -> Route:
        """``plan_route`` for this grid, start and goal (class docstring); the ``yaw``
        is not used (the route is a path of positions)."""
        g = grid.geometry
        sx, sy = clip_cell(g, *start_xy)
        gx, gy = clip_cell(g, *goal)
        goal_cell, start = gy * g.width + gx, sy * g.width + sx
        self.stats["plans"] += 1
        self.last = {"full": False, "flips": 0, "cost_changed": 0,
                     "expanded": sum(s.expanded for s in getattr(self, "searches", {}).values())}
        if not self._follows(grid, goal_cell):
            self.last["full"] = True
            self._build(grid, goal_cell, start)
        else:
            changed = self._sync(grid)
            for relax, search in self.searches.items():
                if relax:
                    search.dirty[changed] = True
                else:
                    search.costs_changed(self, changed, start)
        route = self._plan(g, start, (sx, sy), (gx, gy), goal, t_s)
        self.last["expanded"] = (sum(s.expanded for s in self.searches.values())
                                 - self.last["expanded"])
        self._last_xy = hysteresis_path(route.path, self.route.hysteresis_m)
        return route

    def _plan(self, g, start: int, start_ix, goal_ix, goal, t_s: float) -> Route:
        sx, sy = start_ix
        for relax in (False, True):        # the blocking radius relaxed before the goal
            search = self._search(relax, start)
            entry = self._entry(search, start, sx, sy)
            if entry >= 0:
                return self._route(g, search, search.g, entry, goal, True, relax, t_s)
        for relax in (False, True):
            search = self.searches[relax]
            target = self._nearest_reachable(search, start, goal_ix, goal)
            if target >= 0:
                return self._route(g, search, self._dist, target, None, False, relax, t_s)
        search = self.searches[True]
        return self._publish(search, route_of(g, np.array([sx]), np.array([sy]),
                                              g.cell_to_world(sx, sy), False, True,
                                              search.cost.reshape(self.height, self.width),
                                              t_s))

    def _entry(self, search: _Search, start: int, sx: int, sy: int) -> int:
        """``plan_route``'s entry cell: the start if the goal's search reaches it, else the
        reached cell nearest it within ``ENTRY_REACH`` cells; -1 if none.

        When the search towards a candidate takes long, the candidate's part of the grid is
        flooded: if it turns out small and without the goal, the candidate is out of reach
        without the search expanding the goal's whole part of the grid (as it would, at
        every plan, while the vehicle is shut in)."""
        w, h, goal = self.width, self.height, self.goal_cell
        self.seen_stamp += 2
        shut, open_ = self.seen_stamp - 1, self.seen_stamp
        for dx, dy, _ in ENTRY_OFFSETS:
            x, y = sx + dx, sy + dy
            if not (0 <= x < w and 0 <= y < h):
                continue
            cell = y * w + x
            if cell == goal:
                return cell
            mark = self.seen[cell]
            if search.cost[cell] == np.inf or mark == shut:
                continue                   # blocked cells are never entered
            if not search.towards(self, cell, budget=SEARCH_BUDGET) and mark != open_:
                self.seen_stamp += 1
                n = rk.flood(search.cost, cell, goal, w, h, self.flood_budget, self.seen,
                             self.seen_stamp, self.scratch)
                self.seen[self.scratch[:abs(n)]] = shut if n > 0 else open_
                if n > 0:                  # shut in, the goal not with it
                    continue
            if search.towards(self, cell) and search.g[cell] < np.inf:
                return cell
        return -1

    def _nearest_reachable(self, search: _Search, start: int, goal_ix, goal) -> int:
        """The cell ``plan_route`` heads for when the goal is out of reach: of the cells
        reachable from ``start`` (itself excluded), the one nearest the goal with the
        visits counted; its distances from ``start`` in ``self._dist``. -1 if none.

        A small part of the grid round ``start`` is flooded and scored whole; else the
        candidates are taken ring by ring round the goal among the cells the goal's search
        did not reach, and the nearest verified by an A* from ``start``."""
        w, h = self.width, self.height
        assert self.visits is not None
        score = np.array([*self.origin, self.resolution, float(goal[0]), float(goal[1]),
                          self.route.visit_m])
        visits = self.visits_flat
        self.seen_stamp += 1
        n = rk.flood(search.cost, start, -1, w, h, self.flood_budget, self.seen,
                     self.seen_stamp, self.scratch)
        if n > 0:
            candidate = rk.best_of(self.scratch[:n], start, w, score, visits)
        else:
            search.towards(self, int(search.meta[rk.TARGET]), until_empty=True)
            candidate = rk.nearest_candidate(search.cost, search.g, visits, start,
                                             goal_ix[0], goal_ix[1], w, h, score)
        if candidate < 0:
            return -1
        self._dist[:] = np.inf
        if self._astar is None:
            self._astar = (np.empty((self.n, 2)), np.empty(self.n, dtype=np.int32),
                           np.full(self.n, -1, dtype=np.int32), np.zeros(4, dtype=np.int64))
        keys, cells, slot, meta = self._astar
        n = rk.astar(search.cost, self._dist, keys, cells, slot, meta, w, h,
                     self.resolution, start, candidate, self.heuristic_scale, self.scratch)
        if n < 0:
            return candidate
        return rk.best_of(self.scratch[:n], start, w, score, visits)

    def _route(self, g, search: _Search, dist: np.ndarray, cell: int, goal, reachable: bool,
               relaxed: bool, t_s: float) -> Route:
        w = self.width
        n = rk.descend_cells(dist.reshape(self.height, w), search.cost.reshape(self.height, w),
                             cell % w, cell // w, self.resolution, self._path)
        cells = self._path[:n].copy()
        if not reachable:
            cells = cells[::-1]
            goal = g.cell_to_world(cell % w, cell // w)
        return self._publish(search, route_of(g, cells % w, cells // w, goal, reachable,
                                              relaxed, search.cost.reshape(self.height, w),
                                              t_s))

    @staticmethod
    def _publish(search: _Search, route: Route) -> Route:
        search.published = weakref.ref(route)
        return route



@register_global("dijkstra")
def dijkstra(config: Config, radius_m: float) -> IncrementalRoute:
    """The route of ``vfh-star-global``: ``IncrementalRoute`` with the ``route`` group."""
    return IncrementalRoute(config.group(RouteConfig), radius_m)
