"""Vector Field Histogram (VFH), thesis §4.1, and what every VFH-family planner shares.

Algorithm at a glance (VFH)
---------------------------
1. Active window of ``w_s × w_s`` certainty counts around the vehicle; cell magnitudes
   m = c*²·(a − b·d²) from the cells at or above the occupancy threshold (4.4).
2. Polar obstacle density h_k = Σ m over the cells in sector k (4.5).
3. Smoothing h'_k (4.6), circular over the K sectors.
4. One threshold: sector k is blocked where h'_k > ``planner.vfh_threshold``.
5. Openings → candidates: centre of a narrow opening; near each border of a wide one
   (≥ s_max sectors) and the target direction if it lies inside.
6. Choose the candidate least deviating from the target direction, Δ(c, k_t) (4.21);
   fly towards it at ``cruise_speed`` (no faster than lets the vehicle stop short of
   the first obstacle ahead, nor than keeps the goal outside its turning circles)
   until the next decision (5 Hz).
7. No candidate (every sector blocked): full stop, then a 180° yaw in place (§4.2),
   held until the turn is done; then carry on.

``planning.histogram_planner.HistogramPlanner`` holds the parts VFH, VFH+ and VFH*
share: the window tables, the speed limit, the stop-and-turn manoeuvre and the
``HistogramRecord`` of each decision.
"""

from __future__ import annotations

import numpy as np

from sonarnav.geometry import sector_delta
from sonarnav.planning.histogram import (
    candidate_directions,
    cell_magnitudes,
    polar_density,
    smoothed_density,
)
from sonarnav.planning.histogram_planner import Context, HistogramPlanner, target_sector
from sonarnav.planning.records import Histograms, Plan
from sonarnav.planning.registry import register


@register("vfh")
class VFHPlanner(HistogramPlanner):
    """VFH of §4.1: smoothed polar density, one threshold, least deviation from target.

    ``Decision.record`` is a ``HistogramRecord`` whose ``histograms`` carry ``density``
    (h_k, 4.5), ``primary`` (h'_k, 4.6 — the histogram that is thresholded), ``binary``
    and ``masked`` (both h'_k > vfh_threshold: VFH has neither hysteresis nor a turning
    mask) and the one threshold; ``candidates`` are (sector, Δ(c, k_t)).
    """

    name = "vfh"

    def _plan(self, context: Context) -> Plan:
        p, pose, grid = self.config.planner, context.pose, context.observation.grid
        window = grid.window(pose.x, pose.y, p.window_cells)
        m = cell_magnitudes(window, grid.threshold, context.table)        # eq. 4.4
        density = polar_density(m, context.table)                         # eq. 4.5
        smooth = smoothed_density(density, p.smoothing_l)                 # eq. 4.6
        threshold = context.thresholds.vfh
        blocked = smooth > threshold
        kt = target_sector(pose, context.goal, p.n_sectors)
        candidates = candidate_directions(~blocked, kt, p.s_max)
        costs = [(c, sector_delta(c, kt, p.n_sectors)) for c in candidates]
        chosen = min(costs, key=lambda item: item[1])[0] if costs else None
        histograms = Histograms(magnitudes=m.astype(np.float32), primary=smooth,
                                binary=blocked, masked=blocked.copy(),
                                thresholds=(threshold,), target_sector=kt, density=density)
        return Plan(chosen, costs, histograms)
