"""VFH* (thesis §4.2, eq. 4.19–4.24): VFH+ candidates with an A* look-ahead.

(Over 400 lines: the search keeps the Python reference of its compiled children beside it.)

Algorithm at a glance
---------------------
1. Root: the VFH+ view at the vehicle (``vfh_plus.polar_view``); no candidate → trapped.
2. Search only when an occupied cell of the active window lies between the vehicle and
   the target — inside the corridor of half-width r_obs along the line to the goal —
   or when ``planner.always_search`` is set; otherwise take the VFH+ choice (4.20).
3. A* over projected poses, best first on f(n) = g(n) + h(n) (4.19):
   a. at a popped node, the VFH+ view rebuilt from the *current* certainty map at the
      projected pose (hysteresis 4.13 against the parent's binary histogram); when the
      mask at the node's speed leaves no candidate, the vehicle would brake there, so
      the node is re-evaluated at hover (r_t = 0) — it is a dead end only if no
      direction is free at all;
   b. each candidate c projected one step d_s with the vehicle's own limits (yaw in
      place while c is more than 90° off the nose, then turn at ω_max while flying at
      v_max·cos(error); the speed at the node, which sets its r_t, also respects the
      acceleration limit); k_e is the direction of the resulting step (4.23);
   c. edge cost g0 (4.20) from the root, λ^i·[μ1'·max{Δ(c, k_t), Δ(k_e, k_t)} +
      μ2'·Δ(c, θ_i/α) + μ3'·Δ(c, c_{n−1})] (4.22) from a node at depth i ≥ 1;
   d. heuristic (4.24) h = λ^i·[μ2'·Δ(k_t, θ_i/α) + μ3'·Δ(k_t, c_{n−1})], the cost of
      the next step if it could head straight at the target — admissible because
      μ1' > μ2' + μ3' and Δ obeys the triangle inequality;
   e. goal nodes: depth n_g, or within max(goal tolerance, d_s) of the goal; the first
      goal node popped is the cheapest.
4. Command the first step of the branch to that node; no goal node reachable → trapped
   (full stop and 180° yaw in place).

Map frame throughout: k_e of 4.23 is atan2(Δy, Δx) (the thesis's minus sign belongs to
image coordinates).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config, PlannerConfig, turn_radius
from sonarnav.geometry import (
    Pose,
    angle_diff,
    fractional_sector,
    sector_angle,
    sector_delta,
    sector_width,
)
from sonarnav.planning.clearance import window_free_distance
from sonarnav.planning.histogram import ActiveWindow
from sonarnav.planning.histogram_planner import Context, target_sector
from sonarnav.planning.kernels import search_children
from sonarnav.planning.records import SearchRecord, TreeNode
from sonarnav.planning.registry import register
from sonarnav.planning.vfh_plus import PolarView, VFHPlusPlanner, initial_cost, polar_view


def step_length(p: PlannerConfig, table: ActiveWindow) -> float:
    """d_s (m): ``planner.step_m``, or the window radius / n_g when that is 0."""
    return p.step_m if p.step_m > 0 else table.radius_m / p.n_g


def project_step(pose: Pose, heading: float, d_s: float, max_speed: float,
                 max_yaw_rate: float, speed: float | None = None,
                 max_accel: float = math.inf, *,
                 slow_off_nose: bool = True) -> tuple[Pose, float]:
    """Fly one step of length ``d_s`` (m) towards ``heading`` (rad) from ``pose``.

    Without ``slow_off_nose`` the vehicle flies at V throughout (the thesis's law):
    ``project_arc``. With it, the law the vehicle follows under ``cruise_speed``: while
    the heading error
    u exceeds 90° the vehicle yaws in place; then it turns at ω_max while flying at
    V·cos u (V = v_max). With R = V / ω (or V² / a_max if larger: the vehicle's
    ``turn_radius_m``) the turn covers R·(sin u_a − sin u) of path, so
    the step ends mid-turn at sin u_b = sin u_a − d_s / R, or aligned followed by a
    straight segment. The turning arc is integrated in closed form at V (the widest
    arc the vehicle can fly). The speed at the end of the step is V·cos u_b, no more
    than the vehicle reaches from ``speed`` (m/s) at ``max_accel`` (m/s²) over d_s:
    √(v² + 2·a·d_s). Returns the projected pose and that speed (m/s).
    """
    if not slow_off_nose:
        return project_arc(pose, heading, d_s, max_speed, max_yaw_rate, speed, max_accel)
    e0 = float(angle_diff(heading, pose.yaw))
    s = 1.0 if e0 >= 0 else -1.0          # error e = s·u, u ≥ 0; yaw ψ = heading − s·u
    u_a = min(abs(e0), math.pi / 2)
    r = turn_radius(max_speed, max_yaw_rate, max_accel)
    turn_path = r * detmath.sin(u_a)
    if turn_path >= d_s:
        u_b = detmath.asin(max(detmath.sin(u_a) - d_s / r, 0.0))
        straight = 0.0
    else:
        u_b = 0.0
        straight = d_s - turn_path
    c = heading
    # ∫ R·cos u·(cos ψ, sin ψ) du over u in [u_b, u_a], with ψ = c − s·u
    dx = 0.5 * r * ((u_a - u_b) * detmath.cos(c)
                    + (detmath.sin(c - 2 * s * u_b) - detmath.sin(c - 2 * s * u_a)) / (2 * s))
    dy = 0.5 * r * ((u_a - u_b) * detmath.sin(c)
                    + (detmath.cos(c - 2 * s * u_a) - detmath.cos(c - 2 * s * u_b)) / (2 * s))
    dx += straight * detmath.cos(c)
    dy += straight * detmath.sin(c)
    end_speed = max_speed * detmath.cos(u_b)
    if speed is not None:
        end_speed = min(end_speed, math.sqrt(speed * speed + 2 * max_accel * d_s))
    return Pose(pose.x + dx, pose.y + dy, c - s * u_b), end_speed


def project_arc(pose: Pose, heading: float, d_s: float, max_speed: float,
                max_yaw_rate: float, speed: float | None = None,
                max_accel: float = math.inf) -> tuple[Pose, float]:
    """One step of ``d_s`` (m) towards ``heading`` at constant speed V = ``max_speed``:
    a turn on the circle of radius R = V / ω (or V² / a_max) through the pose until aligned
    (turned angle φ ≤ |heading error|, path R·φ), then straight. A left turn (s = +1)
    from yaw ψ0 ends at x = s·R·(sin(ψ0 + s·φ) − sin ψ0), y = s·R·(cos ψ0 − cos(ψ0 + s·φ))
    relative to the start. The end speed is V, or less as ``project_step`` says."""
    e0 = float(angle_diff(heading, pose.yaw))
    s = 1.0 if e0 >= 0 else -1.0
    r = turn_radius(max_speed, max_yaw_rate, max_accel)
    phi = min(abs(e0), d_s / r)
    psi0 = pose.yaw
    dx = s * r * (detmath.sin(psi0 + s * phi) - detmath.sin(psi0))
    dy = s * r * (detmath.cos(psi0) - detmath.cos(psi0 + s * phi))
    if phi >= abs(e0):
        straight = d_s - r * phi
        dx += straight * detmath.cos(heading)
        dy += straight * detmath.sin(heading)
    end_speed = max_speed
    if speed is not None:
        end_speed = min(end_speed, math.sqrt(speed * speed + 2 * max_accel * d_s))
    return Pose(pose.x + dx, pose.y + dy, psi0 + s * phi), end_speed


def effective_direction(p0: Pose, p1: Pose) -> float:
    """Eq. 4.23: k_e, the direction (rad, map frame) of the step from ``p0`` to ``p1``."""
    return detmath.atan2(p1.y - p0.y, p1.x - p0.x)


def projected_cost(c, target: float, effective: float, yaw: float, previous: float,
                   depth: int, p: PlannerConfig):
    """Eq. 4.22: cost of candidate ``c`` taken from a node at ``depth`` i ≥ 1.

    λ^i·[μ1'·max{Δ(c, k_t), Δ(k_e, k_t)} + μ2'·Δ(c, θ_i/α) + μ3'·Δ(c, c_{n−1})], with
    sectors ``c``, ``target`` (k_t), ``effective`` (k_e), ``previous`` (c_{n−1}) and the
    node's yaw θ_i in rad.
    """
    k = p.n_sectors
    heading = yaw / sector_width(k)
    if isinstance(c, float | int):      # one candidate: plain floats, the same values
        deviation = max(sector_delta(c, target, k), sector_delta(effective, target, k))
    else:
        deviation = np.maximum(sector_delta(c, target, k), sector_delta(effective, target, k))
    return detmath.powi(p.discount, depth) * (p.mu1_proj * deviation
                                                + p.mu2_proj * sector_delta(c, heading, k)
                                                + p.mu3_proj * sector_delta(c, previous, k))


def heuristic(target: float, yaw: float, previous: float, depth: int,
              p: PlannerConfig) -> float:
    """Eq. 4.24: h(n) = λ^i·[μ2'·Δ(k_t, θ_i/α) + μ3'·Δ(k_t, c_{n−1})] at depth i ≥ 1.

    The next step's cost if its candidate were the target direction. At the root
    (depth 0) the unprimed weights of 4.20 are used, a lower bound of g0. Goal nodes
    get 0 (no further step is paid for).
    """
    k = p.n_sectors
    heading = yaw / sector_width(k)
    if depth == 0:
        return float(p.mu2 * sector_delta(target, heading, k)
                     + p.mu3 * sector_delta(target, previous, k))
    return float(detmath.powi(p.discount, depth)
                 * (p.mu2_proj * sector_delta(target, heading, k)
                    + p.mu3_proj * sector_delta(target, previous, k)))


def path_blocked(grid, table: ActiveWindow, pose: Pose, goal, r_obs: float) -> bool:
    """True when an occupied window cell lies between the vehicle and the target.

    "Between": ahead along the line to the goal, no farther than the goal, and nearer to
    the line than r_obs, i.e. its enlarged disc crosses the straight path (m).
    """
    return window_free_distance(grid, table, pose, pose.bearing_to(goal),
                                r_obs) <= pose.distance_to(goal)


@dataclass
class Node:
    """A search node: projected pose, depth, costs, and how it was reached."""

    pose: Pose
    depth: int
    g: float
    h: float
    parent: int                  # index in the tree, −1 for the root
    sector: float | None         # candidate c taken at the parent (None at the root)
    effective: float | None      # k_e of the step from the parent (sector)
    speed: float                 # projected speed (m/s), for r_t at this node
    hysteresis: np.ndarray | None  # binary histogram the node's view starts from
    goal: bool
    expanded: bool = False
    braked: bool = False         # nothing reachable at speed: the node is left from hover

    def record(self) -> TreeNode:
        """The node as the search record keeps it (no histograms)."""
        return TreeNode(self.pose, self.depth, self.g, self.h, self.parent, self.sector,
                        self.effective, self.goal, self.expanded, self.braked)


@dataclass
class SearchResult:
    """The chosen first-step sector (None: no goal node reachable), the tree, the
    branch (node indices root → chosen node) and whether the expansion cap was hit."""

    chosen: float | None
    tree: list[Node]
    path: list[int]
    truncated: bool


Child = tuple[Pose, float, float, float, float]   # pose, speed, k_e, edge cost, h


@dataclass(frozen=True, eq=False)
class Expansion:
    """What every expansion of one search shares: k_{d,n−1} (``previous``, sector), the
    ``goal`` (m), the step d_s (m) and the ``config``, and the same as arrays for
    ``search_children`` — (μ1, μ2, μ3, μ1', μ2', μ3') of eq. 4.20 and 4.22, λ^i for
    i = 0 … n_g + 1 each as ``discount**i`` (as 4.22 and 4.24 compute it), and (d_s,
    v_max, ω_max, a_max, R, slow_off_nose, K) with R = r_t at v_max (``turn_radius_m``) —
    built once per search."""

    previous: float
    goal: tuple[float, float]
    d_s: float
    config: Config
    weights: np.ndarray
    discounts: np.ndarray
    motion: np.ndarray

    @classmethod
    def of(cls, previous: float, goal, d_s: float, config: Config) -> Expansion:
        p, v = config.planner, config.vehicle
        r = v.turn_radius_m(v.max_speed_mps)
        return cls(previous, (float(goal[0]), float(goal[1])), d_s, config,
                   np.array([p.mu1, p.mu2, p.mu3, p.mu1_proj, p.mu2_proj, p.mu3_proj]),
                   np.array([detmath.powi(p.discount, i) for i in range(p.n_g + 2)]),
                   np.array([d_s, v.max_speed_mps, v.max_yaw_rate, v.max_accel_mps2, r,
                             float(p.slow_off_nose), p.n_sectors]))


def lookahead(context: Context, root: PolarView, config: Config) -> SearchResult:
    """Steps 3–4: A* to depth n_g from the root view (candidates already known).

    The context gives the pose, goal and goal tolerance, k_{d,n−1} (``previous``,
    sector) and the speed (m/s). At most ``planner.max_expansions`` nodes are expanded;
    when the cap is hit, the open node of least f stands in for the goal. A node's
    children come from ``_children`` (compiled; ``_children_reference`` is the same,
    formula by formula).
    """
    p = config.planner
    pose, goal, previous = context.pose, context.goal, context.previous
    d_s = step_length(p, context.table)
    goal_radius = max(context.observation.goal_tolerance_m, d_s)
    tree = [Node(pose, 0, 0.0, heuristic(root.target_sector, pose.yaw, previous, 0, p),
                 -1, None, None, context.speed, None, False)]
    heap = [(tree[0].h, 0)]
    expansions = 0
    shared = Expansion.of(previous, goal, d_s, config)
    while heap:
        _, index = heapq.heappop(heap)
        node = tree[index]
        if node.goal:
            return SearchResult(_first_step(tree, index), tree, _branch(tree, index), False)
        if p.max_expansions and expansions >= p.max_expansions:
            heapq.heappush(heap, (node.g + node.h, index))
            break
        expansions += 1
        node.expanded = True
        view = root if index == 0 else _node_view(context, node, config)
        depth = node.depth + 1
        children = _children(node, view, shared)
        for c, (child_pose, child_speed, ke, cost, h) in zip(view.candidates, children,
                                                              strict=True):
            is_goal = depth >= p.n_g or child_pose.distance_to(goal) <= goal_radius
            h = 0.0 if is_goal else h
            tree.append(Node(child_pose, depth, node.g + cost, h, index, c, ke,
                             child_speed, view.binary, is_goal))
            heapq.heappush(heap, (node.g + cost + h, len(tree) - 1))           # 4.19
    if not heap:
        return SearchResult(None, tree, [], False)
    index = min(heap)[1]
    return SearchResult(_first_step(tree, index), tree, _branch(tree, index), True)


def _children_reference(node: Node, view: PolarView, shared: Expansion) -> list[Child]:
    """For each candidate of the node's view: the projected step (3b), its effective
    direction k_e (4.23, sector), its edge cost (4.20 from the root, 4.22 below it) and
    the heuristic at the child (4.24, used unless the child is a goal node)."""
    p, v = shared.config.planner, shared.config.vehicle
    previous, goal, d_s = shared.previous, shared.goal, shared.d_s
    k, kt = p.n_sectors, view.target_sector
    out = []
    for c in view.candidates:
        child_pose, child_speed = project_step(node.pose, sector_angle(c, k), d_s,
                                               v.max_speed_mps, v.max_yaw_rate,
                                               node.speed, v.max_accel_mps2,
                                               slow_off_nose=p.slow_off_nose)
        ke = fractional_sector(effective_direction(node.pose, child_pose), k)
        if node.sector is None:                                            # the root
            cost = float(initial_cost(c, kt, node.pose.yaw, previous, p))   # 4.20
        else:
            cost = float(projected_cost(c, kt, ke, node.pose.yaw, node.sector,
                                        node.depth, p))                    # 4.22
        h = heuristic(target_sector(child_pose, goal, k), child_pose.yaw, c,
                      node.depth + 1, p)                                   # 4.24
        out.append((child_pose, child_speed, ke, cost, h))
    return out


def _children(node: Node, view: PolarView, shared: Expansion) -> list[Child]:
    """:func:`_children_reference` by the compiled ``planning.kernels.search_children``."""
    if not view.candidates:
        return []
    node_sector = math.nan if node.sector is None else node.sector
    rows = search_children(node.pose.x, node.pose.y, node.pose.yaw, node.speed,
                           node_sector, node.depth, np.array(view.candidates),
                           view.target_sector, shared.previous, shared.goal[0],
                           shared.goal[1], shared.weights, shared.discounts,
                           shared.motion).tolist()
    return [(Pose(x, y, yaw), speed, ke, cost, h) for x, y, yaw, speed, ke, cost, h in rows]


def _node_view(context: Context, node: Node, config: Config) -> PolarView:
    """The VFH+ view at a projected node; if nothing is reachable at the node's speed,
    the vehicle brakes there (it can hover), so the view at speed 0 is used instead
    (``planner.hover_nodes``; the thesis leaves such a node without children)."""
    grid, table, goal = context.observation.grid, context.table, context.goal
    view = polar_view(grid, table, node.pose, goal, node.speed, config, context.thresholds,
                      node.hysteresis)
    if not view.candidates and node.speed > 0 and config.planner.hover_nodes:
        node.speed = 0.0
        node.braked = True
        view = polar_view(grid, table, node.pose, goal, 0.0, config, context.thresholds,
                          node.hysteresis)
    return view


def _branch(tree: list[Node], index: int) -> list[int]:
    path = [index]
    while tree[path[-1]].parent >= 0:
        path.append(tree[path[-1]].parent)
    return path[::-1]


def _first_step(tree: list[Node], index: int) -> float | None:
    branch = _branch(tree, index)
    return tree[branch[1]].sector if len(branch) > 1 else None


@register("vfh-star", aliases=("vfh*",))
class VFHStarPlanner(VFHPlusPlanner):
    """VFH*: the VFH+ planner whose choice comes from an A* look-ahead when the straight
    line to the target is blocked.

    ``HistogramRecord.search`` is a ``SearchRecord`` (tree, chosen branch, expansion cap
    hit, d_s) when the search ran, else None; ``Decision.searched`` says the same.
    """

    name = "vfh-star"

    def _choose(self, context: Context, view: PolarView, candidates: list[tuple[float, float]]
                ) -> tuple[float | None, SearchRecord | None]:
        p = self.config.planner
        if not candidates or not (p.always_search
                                  or path_blocked(context.observation.grid, context.table,
                                                  context.pose, context.goal, self.r_obs)):
            return super()._choose(context, view, candidates)
        result = lookahead(context, view, self.config)
        search = SearchRecord(tuple(n.record() for n in result.tree), tuple(result.path),
                              result.truncated, step_length(p, context.table))
        return result.chosen, search
