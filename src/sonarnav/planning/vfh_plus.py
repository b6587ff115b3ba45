"""VFH+ (thesis §4.2, eq. 4.7–4.20): enlarged, hysteretic, masked polar histogram.

Algorithm at a glance
---------------------
1. Cell magnitudes m = c*²·(a − b·d²) in the active window (4.4).
2. Enlarge every occupied cell by r_obs = r_quadrotor + r_buffer (4.8): it covers the
   sectors within γ = arcsin(r_obs / d) of its direction β (4.7, 4.9, 4.12); the primary
   histogram H^p_k sums the magnitudes of the cells covering sector k (4.10–4.11).
3. Binary histogram with hysteresis against the previous decision's (4.13).
4. Masked histogram (4.14–4.18): at turn radius r_t = v / ω_max, directions beyond
   the first occupied cell met by the left or right turning circle are blocked.
5. Openings of the masked histogram → candidate directions (as VFH).
6. Choose the candidate c of least cost (4.20):
   g0(c) = μ1·Δ(c, k_t) + μ2·Δ(c, θ/α) + μ3·Δ(c, k_{d,n−1}).

Speed for r_t: the vehicle's forward speed, from the observation. At hover r_t = 0 and nothing
is masked beyond the enlarged cells themselves — the quadrotor can yaw in place.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sonarnav.config import Config, PlannerConfig
from sonarnav.geometry import Pose, sector_delta, sector_width
from sonarnav.planning.clearance import obstacle_offsets
from sonarnav.planning.histogram import (
    ActiveWindow,
    Thresholds,
    binary_histogram,
    candidate_directions,
    cell_magnitudes,
    masked_histogram,
    primary_histogram,
    turn_limits,
)
from sonarnav.planning.histogram_planner import Context, HistogramPlanner, target_sector
from sonarnav.planning.kernels import candidate_sectors, initial_costs, polar_view_kernel
from sonarnav.planning.records import Histograms, Plan, SearchRecord
from sonarnav.planning.registry import register


@dataclass(frozen=True, eq=False)
class PolarView:
    """The VFH+ histograms and candidates at one pose (root or projected node).

    ``primary`` float (K,); ``binary`` and ``masked`` bool (K,), True = blocked;
    ``left_span``/``right_span`` (rad) give φ_l = θ + left_span, φ_r = θ − right_span;
    ``candidates`` are float sectors; ``turn_radius`` r_t (m) used for the mask.
    """

    magnitudes: np.ndarray
    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    left_span: float
    right_span: float
    turn_radius: float
    target_sector: float
    candidates: tuple[float, ...]

    def histograms(self, tau: Thresholds) -> Histograms:
        """The view's histograms as a decision records them."""
        return Histograms(magnitudes=self.magnitudes.astype(np.float32),
                          primary=self.primary, binary=self.binary, masked=self.masked,
                          thresholds=(tau.low, tau.high), target_sector=self.target_sector,
                          limits=(self.left_span, self.right_span),
                          turn_radius=self.turn_radius)


def polar_view(grid, table: ActiveWindow, pose: Pose, goal, speed: float, config: Config,
               tau: Thresholds, previous_binary: np.ndarray | None) -> PolarView:
    """Steps 1–5 of VFH+ at ``pose`` flying at ``speed`` (m/s) on the current map, with
    the thresholds ``tau``.

    ``previous_binary`` is the hysteresis state H^b_{n−1} of eq. 4.13 (None = all free).
    Steps 1–4 run in the compiled ``planning.kernels.polar_view_kernel``; the result is
    the same, bit for bit, as :func:`polar_view_reference`'s.
    """
    p = config.planner
    r_t = config.vehicle.turn_radius_m(speed)
    previous = table.all_free if previous_binary is None else previous_binary
    m, primary, binary, masked, left, right = polar_view_kernel(
        grid.counts, grid._grid_params, pose.x, pose.y, pose.yaw, grid.threshold,
        table.factor, *table.incidence_runs, table.dx, table.dy, r_t,
        (r_t + table.r_obs) * (r_t + table.r_obs), tau.low, tau.high, previous)
    kt = target_sector(pose, goal, p.n_sectors)
    candidates = tuple(candidate_sectors(~masked, kt, p.s_max).tolist())
    return PolarView(m, primary, binary, masked, left, right, r_t, kt, candidates)


def polar_view_reference(grid, table: ActiveWindow, pose: Pose, goal, speed: float,
                         config: Config, tau: Thresholds,
                         previous_binary: np.ndarray | None) -> PolarView:
    """:func:`polar_view` formula by formula with NumPy, one function per equation: the
    oracle of the compiled kernel."""
    p = config.planner
    window = grid.window(pose.x, pose.y, p.window_cells)
    m = cell_magnitudes(window, grid.threshold, table)                   # eq. 4.4
    primary = primary_histogram(m, table)                                # eq. 4.10–4.12
    binary = binary_histogram(primary, tau.low, tau.high, previous_binary)     # 4.13
    r_t = config.vehicle.turn_radius_m(speed)
    dx, dy = obstacle_offsets(window, grid.threshold, table, pose, grid.geometry)
    left, right = turn_limits(dx, dy, pose.yaw, r_t, table.r_obs)        # eq. 4.14–4.17
    masked = masked_histogram(binary, pose.yaw, left, right)             # eq. 4.18
    kt = target_sector(pose, goal, p.n_sectors)
    candidates = tuple(candidate_directions(~masked, kt, p.s_max))
    return PolarView(m, primary, binary, masked, left, right, r_t, kt, candidates)


def initial_cost(candidates, target: float, yaw: float, previous: float,
                 p: PlannerConfig) -> np.ndarray:
    """Eq. 4.20: g0(c) = μ1·Δ(c, k_t) + μ2·Δ(c, θ/α) + μ3·Δ(c, k_{d,n−1}) per candidate.

    ``candidates``, ``target`` and ``previous`` are (float) sectors, ``yaw`` θ in rad;
    Δ is eq. 4.21. Returns an array of the candidates' shape (sector units). The oracle
    of ``planning.kernels.initial_costs``, which the planner runs."""
    k = p.n_sectors
    c = np.asarray(candidates, dtype=float)
    heading = yaw / sector_width(k)
    return np.asarray(p.mu1 * sector_delta(c, target, k) + p.mu2 * sector_delta(c, heading, k)
                      + p.mu3 * sector_delta(c, previous, k))


@register("vfh-plus", aliases=("vfh+",))
class VFHPlusPlanner(HistogramPlanner):
    """VFH+: the least-cost (4.20) candidate of the masked histogram (4.18).

    State between decisions: the binary histogram (hysteresis, 4.13) and the previous
    direction k_{d,n−1}; ``reset`` clears it.
    ``Decision.record`` is a ``HistogramRecord`` with the view's histograms (primary,
    binary, masked, turn limits and r_t) and the candidates as (sector, g0).
    """

    name = "vfh-plus"

    def __init__(self, config: Config) -> None:
        super().__init__(config)
        self._binary: np.ndarray | None = None

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Clear the hysteresis state and the previous direction."""
        super().reset(rng)
        self._binary = None

    def _plan(self, context: Context) -> Plan:
        p, pose = self.config.planner, context.pose
        view = polar_view(context.observation.grid, context.table, pose, context.goal,
                          context.speed, self.config, context.thresholds, self._binary)
        self._binary = view.binary
        costs = initial_costs(np.asarray(view.candidates, dtype=float), view.target_sector,
                              pose.yaw / sector_width(p.n_sectors), context.previous,
                              p.n_sectors, p.mu1, p.mu2, p.mu3)             # eq. 4.20
        candidates = [(c, float(g)) for c, g in zip(view.candidates, costs, strict=True)]
        chosen, search = self._choose(context, view, candidates)
        return Plan(chosen, candidates, view.histograms(context.thresholds), search)

    def _choose(self, context: Context, view: PolarView, candidates: list[tuple[float, float]]
                ) -> tuple[float | None, SearchRecord | None]:
        """VFH+ takes the least-cost candidate (None when there is none: trapped); no
        search record."""
        chosen = min(candidates, key=lambda item: item[1])[0] if candidates else None
        return chosen, None
