"""A global route on the vehicle's own certainty grid: the cost map, the shortest path to
the goal, and the sub-goal ("carrot") a local planner steers for.

The global/local split of nav2 and of ArduPilot's Dijkstra + BendyRuler avoidance,
built only on what the vehicle has mapped (never the truth world):

* **cost map** (``cost_map``): a cell is *blocked* when an occupied cell (count >=
  threshold) lies within ``vehicle radius + half a cell`` of its centre, and beyond the
  grid (the operating area); a soft cost ``1 + soft_weight·(1 − (d − r_b)/soft_m)²``
  rises towards obstacles within ``soft_m`` of the blocked band, and likewise towards
  the edge of the cells no beam has yet declared free (a wall beside the path may not be
  mapped yet), which themselves cost ``unknown_cost`` more — in all 1 + soft_weight +
  unknown_cost (treating them as free makes the path cut through walls not yet
  mapped); cells near the previous path cost ``hysteresis`` times
  less, so the route does not flip as walls appear; ``visits`` adds a cost where the
  vehicle has already been (used when the goal is out of reach);
* **distances** (``grid_dijkstra``, compiled): 8-connected Dijkstra from the goal cell,
  edge cost = step length × the mean cost of its two cells, no corner cutting;
* **path** (``descend``): back from the vehicle's cell along the predecessors of a
  least-cost path (the neighbour of least distance plus step cost);
* **sub-goal** (``carrot``): the farthest path point within ``carrot_m`` of path length
  that the vehicle sees along a line that crosses no blocked cell.

When the goal cannot be reached on the current map, ``plan_route`` first relaxes the
blocking radius to the vehicle radius alone (a door the smeared jambs have narrowed),
then heads for the reachable cell nearest the goal, each visit of a cell counting
``visit_m`` metres against it (so that the vehicle, having looked from there, moves on).

Its parameters, and those of ``vfh-star-global`` that uses it, are the group ``route``
(``RouteConfig``).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from sonarnav import detmath
from sonarnav.config import GRID_MODELS, check_ranges, param, register_group
from sonarnav.jit import kernel
from sonarnav.planning.route_kernels import farthest_seen

SQRT2 = math.sqrt(2.0)


@register_group("route")
@dataclass(frozen=True)
class RouteConfig:
    """The global layer of ``vfh-star-global`` (``planning.route``): a shortest path on the
    vehicle's own certainty grid and the sub-goal handed to the local planner; and its
    narrow-passage mode. Not used by the thesis's planners."""

    # the map the route and its local planner use: finer cells and carving keep 0.9-1.2 m
    # doors open through the jambs' smear, and a missed echo no longer declares the space
    # behind a wall free (the route would cut through the wall's first unmapped cell)
    map_cell_m: float = param(0.075, "m", "vfh-star-global maps on cells of this side "
                              "(instead of grid.cell_m)", 0.02, 2)
    map_miss_shadow: bool = param(True, "", "vfh-star-global: grid.miss_shadow for its map")
    map_model: str = param("carving", "", "vfh-star-global: grid.model for its map (carving "
                           "keeps doors open that the jambs' arcs would close)",
                           choices=GRID_MODELS)
    replan_s: float = param(1.0, "s", "replan at least this often, and at once when the "
                            "local planner is trapped or the sub-goal is lost", 0.1, 60)
    carrot_m: float = param(3.0, "m", "sub-goal: the farthest seen path point within this",
                            0.2, 50)
    carrot_min_m: float = param(2.0, "m", "a nearer sub-goal is pushed out to this distance "
                                "along its bearing (VFH* slows for a near goal)", 0.1, 50)
    final_m: float = param(1.0, "m", "within this of the goal, in sight: fly straight at it, "
                           "slowly", 0, 10)
    soft_m: float = param(0.6, "m", "soft cost band beyond the blocked cells and the edge of "
                          "the unexplored", 0.01, 10)
    soft_weight: float = param(4.0, "", "extra cost at the edge of the blocked band", 0, 1e3)
    unknown_cost: float = param(1.0, "", "extra cost of a cell not yet declared free", 0,
                                1e3)
    hysteresis: float = param(0.7, "", "cost factor near the previous path (< 1 keeps it)",
                              0, 1, open_lo=True)
    hysteresis_m: float = param(0.0, "m", "the hysteresis covers this length of the "
                                "previous path from where it began (0: all of it; the "
                                "shorter, the cheaper each repair)", 0, 1e3,
                                stored_default=False)
    visit_cost: float = param(0.2, "", "extra path cost per visit of a cell (memory)", 0,
                              1e3)
    visit_m: float = param(0.5, "m", "goal out of reach: each visit of a cell counts this "
                           "much against heading for it", 0, 100)
    look_s: float = param(2.0, "s", "on reaching such a cell: yaw in place this long to look "
                          "again", 0, 60)
    narrow_ahead_m: float = param(2.5, "m", "look this far along the path for a narrow gap",
                                  0.1, 20)
    narrow_margin_m: float = param(0.45, "m", "a gap narrower than 2·r_obs + this is "
                                   "narrow: VFH+ leaves a sector or two open in it", 0, 5)
    narrow_buffer_m: float = param(0.03, "m", "clearance kept beyond the vehicle radius "
                                   "when following the route through a narrow gap", 0, 1)
    narrow_speed_mps: float = param(0.5, "m/s", "speed limit through a narrow gap", 0.01, 10)
    def __post_init__(self) -> None:
        check_ranges(self)


@dataclass(frozen=True, eq=False)
class Route:
    """One global plan on the certainty grid.

    ``path`` (N, 2) cell centres (m) from the vehicle's cell to the target; ``target``
    the cell (m) planned to: the goal's, or when ``reachable`` is False the reachable
    cell nearest the goal; ``cost`` the cost map used (``[iy, ix]``, inf = blocked; never
    changed afterwards); ``relaxed`` True when the blocking radius had to be relaxed;
    ``t_s`` the time of the plan (s).
    """

    path: np.ndarray
    target: tuple[float, float]
    reachable: bool
    relaxed: bool
    cost: np.ndarray
    t_s: float

    @property
    def length_m(self) -> float:
        """Length of the path (m)."""
        if len(self.path) < 2:
            return 0.0
        return float(np.sum(detmath.hypot_array(*np.diff(self.path, axis=0).T)))


def clearance_field(mask: np.ndarray, resolution: float) -> np.ndarray:
    """Distance (m) from every cell centre to the nearest centre of a ``mask`` cell (inf
    if there is none)."""
    if not mask.any():
        return np.full(mask.shape, np.inf)
    return ndimage.distance_transform_edt(~mask) * resolution


def undeclared(grid) -> np.ndarray:
    """Cells no beam has yet declared free (``CertaintyGrid.undeclared_window`` over the
    whole grid): never covered, or echoed and not yet de-voted below the initial value."""
    return ~grid.explored | (grid.echoed & (grid.counts >= max(grid.config.initial, 1)))


def block_radius_m(radius_m: float, resolution: float) -> float:
    """How near (m) an occupied cell's centre blocks a cell for the route: the vehicle
    radius ``radius_m`` plus half a cell of side ``resolution`` (m)."""
    return radius_m + 0.5 * resolution


def cost_map(grid, clearance: np.ndarray, route: RouteConfig, radius_m: float, *,
             previous: np.ndarray | None = None, visits: np.ndarray | None = None,
             relax: bool = False) -> np.ndarray:
    """The cost of every cell (module docstring): float64 ``[iy, ix]``, inf = blocked.

    ``radius_m`` is the vehicle radius (m); ``previous`` a boolean mask of the cells near
    the previous path; ``visits`` visit counts per cell; ``relax`` blocks only within the
    vehicle radius itself.
    """
    res = grid.geometry.resolution
    block_m = radius_m if relax else block_radius_m(radius_m, res)
    unknown = undeclared(grid)
    # the soft cost keeps the path off walls, and off the edge of the unexplored (a wall
    # beside the path may not be mapped yet)
    margin = np.minimum(clearance, clearance_field(unknown & ~grid.occupied, res) + block_m)
    near = np.clip((block_m + route.soft_m - margin) / route.soft_m, 0.0, 1.0)
    cost = 1.0 + route.soft_weight * near * near
    cost += route.unknown_cost * unknown
    if visits is not None:
        cost += route.visit_cost * visits
    if previous is not None:
        cost = np.where(previous, cost * route.hysteresis, cost)
    cost[clearance <= block_m] = np.inf
    return cost


@kernel
def grid_dijkstra(cost, start_ix: int, start_iy: int, resolution: float):
    """Least cost (m × cost units) from the cell ``(start_ix, start_iy)`` to every cell of
    the 8-connected grid of ``cost`` (inf = blocked; the start cell is entered even if
    blocked). A step costs its length (m) times the mean cost of its two cells; a
    diagonal step needs both cells beside it open (no corner cutting)."""
    h, w = cost.shape
    dist = np.full((h, w), np.inf)
    dist[start_iy, start_ix] = 0.0
    heap = [(0.0, start_iy * w + start_ix)]
    while heap:
        d, index = heapq.heappop(heap)
        iy, ix = index // w, index % w
        if d > dist[iy, ix]:
            continue
        here = cost[iy, ix] if cost[iy, ix] < np.inf else 1.0
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                if dx == 0 and dy == 0:
                    continue
                ny, nx = iy + dy, ix + dx
                if ny < 0 or ny >= h or nx < 0 or nx >= w or cost[ny, nx] == np.inf:
                    continue
                length = resolution
                if dx != 0 and dy != 0:
                    if cost[iy, nx] == np.inf or cost[ny, ix] == np.inf:
                        continue
                    length = resolution * SQRT2
                nd = d + length * 0.5 * (here + cost[ny, nx])
                if nd < dist[ny, nx]:
                    dist[ny, nx] = nd
                    heapq.heappush(heap, (nd, ny * w + nx))
    return dist


@kernel
def descend(dist, cost, ix: int, iy: int, resolution: float):
    """Cells ``(ix, iy)`` from the given one back along a least-cost path of
    ``grid_dijkstra(cost, …)`` to its start: each step to the neighbour ``n`` (a legal
    move: no corner cutting) of least ``dist[n]`` + the step's cost, the predecessor of an
    optimal path; stops where no neighbour lowers the distance."""
    h, w = dist.shape
    cells = [(ix, iy)]
    for _ in range(h * w):
        here = cost[iy, ix] if cost[iy, ix] < np.inf else 1.0
        best, bx, by = dist[iy, ix], ix, iy
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                ny, nx = iy + dy, ix + dx
                if (dx == 0 and dy == 0) or not (0 <= ny < h and 0 <= nx < w):
                    continue
                if dist[ny, nx] >= dist[iy, ix]:
                    continue
                length = resolution
                if dx != 0 and dy != 0:
                    if cost[iy, nx] == np.inf or cost[ny, ix] == np.inf:
                        continue
                    length = resolution * SQRT2
                there = cost[ny, nx] if cost[ny, nx] < np.inf else 1.0
                via = dist[ny, nx] + length * 0.5 * (here + there)
                if via < best or (bx == ix and by == iy):
                    best, bx, by = via, nx, ny
        if bx == ix and by == iy:
            break
        ix, iy = bx, by
        cells.append((ix, iy))
    return cells


@kernel
def line_open(blocked, x0: float, y0: float, x1: float, y1: float, origin_x: float,
              origin_y: float, resolution: float) -> bool:
    """True if the segment (m) crosses no ``blocked`` cell (sampled every quarter cell;
    points beyond the grid count as blocked)."""
    h, w = blocked.shape
    length = detmath.hypot(x1 - x0, y1 - y0)
    n = max(1, math.ceil(length / (0.25 * resolution)))
    for k in range(n + 1):
        t = k / n
        ix = math.floor((x0 + t * (x1 - x0) - origin_x) / resolution)
        iy = math.floor((y0 + t * (y1 - y0) - origin_y) / resolution)
        if ix < 0 or iy < 0 or ix >= w or iy >= h or blocked[iy, ix]:
            return False
    return True


def hysteresis_path(path: np.ndarray, length_m: float) -> np.ndarray:
    """The points of ``path`` (N × 2, m) the hysteresis covers: those within
    ``length_m`` (m) of its start along it, the first always; all of them for 0."""
    if length_m <= 0 or len(path) < 2:
        return path
    along = np.concatenate(([0.0], np.cumsum(detmath.hypot_array(*np.diff(path, axis=0).T))))
    return path[:max(int(np.searchsorted(along, length_m, side="right")), 1)]


def plan_route(grid, start_xy, goal, route: RouteConfig, radius_m: float, t_s: float, *,
               previous: Route | None = None, visits: np.ndarray | None = None) -> Route:
    """The route from ``start_xy`` to ``goal`` (m) on the current certainty grid."""
    g = grid.geometry
    clearance = clearance_field(grid.occupied, g.resolution)
    near_previous = None
    if previous is not None and len(previous.path):
        near_previous = np.zeros(g.shape, dtype=bool)
        kept = hysteresis_path(previous.path, route.hysteresis_m)
        ix, iy = g.world_to_cell(kept[:, 0], kept[:, 1])
        inside = g.contains_cell(ix, iy)
        near_previous[iy[inside], ix[inside]] = True
        near_previous = ndimage.binary_dilation(near_previous, iterations=2)
    sx, sy = clip_cell(g, *start_xy)
    gx, gy = clip_cell(g, *goal)
    costs = []
    for relax in (False, True):    # the blocking radius relaxed before giving up the goal
        cost = cost_map(grid, clearance, route, radius_m, previous=near_previous,
                        visits=visits, relax=relax)
        costs.append(cost)
        from_goal = grid_dijkstra(cost, gx, gy, g.resolution)
        if np.isfinite(from_goal[sy, sx]) or _open_near(from_goal, sx, sy):
            sx, sy = _entry_cell(from_goal, sx, sy)
            ix, iy = np.array(descend(from_goal, cost, sx, sy, g.resolution)).T
            return route_of(g, ix, iy, goal, True, relax, cost, t_s)
    for relaxed, cost in zip((False, True), costs, strict=True):
        from_start = grid_dijkstra(cost, sx, sy, g.resolution)
        reachable = np.isfinite(from_start)
        reachable[sy, sx] = False
        if reachable.any():
            cx, cy = g.cell_to_world(*np.meshgrid(np.arange(g.width), np.arange(g.height)))
            score = detmath.hypot_array(cx - goal[0], cy - goal[1])
            if visits is not None:
                score = score + route.visit_m * visits
            ty, tx = np.unravel_index(np.argmin(np.where(reachable, score, np.inf)),
                                      score.shape)
            ix, iy = np.array(descend(from_start, cost, int(tx), int(ty), g.resolution)).T
            target = g.cell_to_world(int(tx), int(ty))
            return route_of(g, ix[::-1], iy[::-1], target, False, relaxed, cost, t_s)
    return route_of(g, np.array([sx]), np.array([sy]), g.cell_to_world(sx, sy), False, True,
                    costs[-1], t_s)


def clip_cell(g, x: float, y: float) -> tuple[int, int]:
    """The cell ``(ix, iy)`` of the point ``(x, y)`` (m), clipped to the grid ``g``."""
    ix, iy = g.world_to_cell(x, y)
    return min(max(ix, 0), g.width - 1), min(max(iy, 0), g.height - 1)


def _open_near(dist: np.ndarray, ix: int, iy: int, reach: int = 3) -> bool:
    """True if a reachable cell lies within ``reach`` cells (the vehicle may sit in the
    blocked band next to a wall it has just mapped)."""
    window = dist[max(iy - reach, 0):iy + reach + 1, max(ix - reach, 0):ix + reach + 1]
    return bool(np.isfinite(window).any())


def _entry_cell(dist: np.ndarray, ix: int, iy: int, reach: int = 3) -> tuple[int, int]:
    """The cell itself when reachable, else the reachable cell nearest it within
    ``reach`` cells."""
    if np.isfinite(dist[iy, ix]):
        return ix, iy
    y0, x0 = max(iy - reach, 0), max(ix - reach, 0)
    window = dist[y0:iy + reach + 1, x0:ix + reach + 1]
    jy, jx = np.nonzero(np.isfinite(window))
    ox, oy = jx + x0 - ix, jy + y0 - iy
    k = int(np.argmin(ox * ox + oy * oy))
    return int(jx[k] + x0), int(jy[k] + y0)


def route_of(g, ix: np.ndarray, iy: np.ndarray, target, reachable: bool, relaxed: bool,
             cost: np.ndarray, t_s: float) -> Route:
    """The ``Route`` through the cells ``(ix[k], iy[k])`` of the grid ``g``."""
    x, y = g.cell_to_world(ix, iy)
    path = np.column_stack([np.atleast_1d(x), np.atleast_1d(y)])
    return Route(path, (float(target[0]), float(target[1])), reachable, relaxed, cost, t_s)


def carrot(route: Route, grid, start_xy, goal, carrot_m: float) -> tuple[float, float]:
    """The sub-goal: the farthest point of the path within ``carrot_m`` of path length
    seen from ``start_xy`` across cells that are neither blocked nor undeclared (the
    local planner is steered into space the sonars have seen, not through a wall not yet
    mapped); the goal itself when it is the end of the path and so seen; the first path
    point after the start when none is seen."""
    path = route.path
    if len(path) < 2:
        return route.target if route.reachable is False else (float(goal[0]), float(goal[1]))
    g = grid.geometry
    along = np.concatenate([[0.0], np.cumsum(detmath.hypot_array(*np.diff(path, axis=0).T))])
    # blocked: ~isfinite(route.cost) | undeclared(grid), read cell by cell along each line
    best = farthest_seen(path, along, carrot_m, float(start_xy[0]), float(start_xy[1]),
                         route.cost.reshape(-1), grid.counts, grid.explored, grid.echoed,
                         max(grid.config.initial, 1), g.origin_x, g.origin_y, g.resolution)
    if best == len(path) - 1 and route.reachable:
        return float(goal[0]), float(goal[1])
    return float(path[best, 0]), float(path[best, 1])


def narrowest_gap_m(route: Route, grid, ahead_m: float, reach_m: float = 2.0) -> float:
    """Width (m) of the narrowest gap the path passes through within ``ahead_m`` of path
    length: at each path cell, the free distance to the nearest occupied cell along the
    path's normal on the left plus that on the right (each up to ``reach_m``, measured
    from the cell centre, marched a quarter cell at a time); inf where the path runs in
    the open or beside a single wall (an obstacle on one side only is no gap)."""
    path = route.path
    if len(path) < 2:
        return math.inf
    along = np.concatenate([[0.0], np.cumsum(detmath.hypot_array(*np.diff(path, axis=0).T))])
    g = grid.geometry
    return gap_along(grid.counts, grid.config.threshold, path[along <= ahead_m + 1e-9],
                     g.origin_x, g.origin_y, g.resolution, reach_m)


@kernel
def gap_along(counts, threshold: int, path, origin_x: float, origin_y: float,
              resolution: float, reach_m: float) -> float:
    """``narrowest_gap_m`` over the points of ``path`` (N, 2), the normal of each taken
    from its neighbours on the path; a cell is occupied when ``counts >= threshold``."""
    h, w = counts.shape
    n = path.shape[0]
    step = 0.25 * resolution
    narrowest = math.inf
    for k in range(n):
        a, b = max(k - 1, 0), min(k + 1, n - 1)
        tx, ty = path[b, 0] - path[a, 0], path[b, 1] - path[a, 1]
        norm = detmath.hypot(tx, ty)
        if norm == 0.0:
            continue
        nx, ny = -ty / norm, tx / norm
        width = 0.0
        sides = 0
        for side in (1.0, -1.0):
            t = step
            while t <= reach_m:
                ix = math.floor((path[k, 0] + side * t * nx - origin_x) / resolution)
                iy = math.floor((path[k, 1] + side * t * ny - origin_y) / resolution)
                if ix < 0 or iy < 0 or ix >= w or iy >= h or counts[iy, ix] >= threshold:
                    width += t
                    sides += 1
                    break
                t += step
        if sides == 2 and width < narrowest:
            narrowest = width
    return narrowest
