"""Virtual Force Field (VFF), thesis eq. 4.1–4.3 — the background method of §4.1.

Algorithm at a glance
---------------------
1. Active window: the ``w_s × w_s`` certainty counts around the vehicle; only cells at or
   above the occupancy threshold are obstacles (c*).
2. Repulsive force of each cell (4.1): F_ij = exp(−(d_x² + d_y²) / w_s) · c*_ij, with the
   distances in cells, pointing from the cell towards the vehicle.
3. Total repulsion (4.2): F_r = Σ F_ij.
4. Resultant (4.3): F = F_a + k_r F_r, with a constant attraction |F_a| towards the goal;
   the command heading is the direction of F.
"""

from __future__ import annotations

import math
import time

import numpy as np

from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.planning.base import Command, Decision, cruise_speed


def window_offsets(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell offsets ``(dx, dy)`` (in cells) of a ``size × size`` window from its centre."""
    half = size // 2
    r = np.arange(size) - half
    dx, dy = np.meshgrid(r, r)  # dx[j, i] = i - half, dy[j, i] = j - half
    return dx.astype(float), dy.astype(float)


def repulsive_force(window: np.ndarray, threshold: int) -> np.ndarray:
    """Eq. 4.1–4.2: total repulsive force ``(F_x, F_y)`` of an active window.

    ``window`` is a ``w_s × w_s`` array of certainty counts centred on the vehicle; the
    force is in cell units (the thesis's d_x, d_y are cell distances).
    """
    size = window.shape[0]
    dx, dy = window_offsets(size)
    c_star = np.where(window >= threshold, window, 0).astype(float)
    d2 = dx**2 + dy**2
    magnitude = np.exp(-d2 / size) * c_star                       # eq. 4.1
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.sqrt(d2)
        ux = np.where(d > 0, -dx / d, 0.0)                         # cell → vehicle
        uy = np.where(d > 0, -dy / d, 0.0)
    return np.array([np.sum(magnitude * ux), np.sum(magnitude * uy)])  # eq. 4.2


class VFFPlanner:
    """Potential-field planner of eq. 4.1–4.3 (no histogram, no look-ahead)."""

    name = "vff"

    def __init__(self, config: Config) -> None:
        self.config = config

    def reset(self) -> None:
        """VFF keeps no state between decisions."""

    def decide(self, grid, pose: Pose, goal) -> Decision:
        start = time.perf_counter()
        p = self.config.planner
        window = grid.window(pose.x, pose.y, p.window_cells)
        f_r = repulsive_force(window, grid.threshold)
        bearing = pose.bearing_to(goal)
        f_a = p.vff_attraction * np.array([math.cos(bearing), math.sin(bearing)])
        f = f_a + p.vff_repulsion * f_r                                # eq. 4.3
        heading = math.atan2(f[1], f[0])
        speed = cruise_speed(heading, pose.yaw, self.config.vehicle.max_speed_mps)
        return Decision(
            command=Command(heading=heading, speed=speed),
            compute_s=time.perf_counter() - start,
            details={"window": window, "attraction": f_a, "repulsion": f_r, "force": f},
        )
