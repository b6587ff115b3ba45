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

Its parameters are the group ``vff`` (``VFFConfig``): |F_a| and k_r.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config, check_ranges, param, register_group
from sonarnav.planning.base import Decision, Observation, nominal_speed
from sonarnav.planning.histogram import window_offsets
from sonarnav.planning.registry import register
from sonarnav.types import Command


@register_group("vff")
@dataclass(frozen=True)
class VFFConfig:
    """VFF (eq. 4.1–4.3, ``planning.vff``): the attraction towards the goal and the gain
    on the repulsion."""

    attraction: float = param(1.0, "", "attraction |F_a| towards the goal (eq. 4.2)",
                              0, 1e6)
    repulsion: float = param(0.01, "", "gain k_r on F_r before adding it to F_a (eq. 4.3; "
                             "thesis silent)", 0, 1e6)

    def __post_init__(self) -> None:
        check_ranges(self)


def repulsive_force(window: np.ndarray, threshold: int) -> np.ndarray:
    """Eq. 4.1–4.2: total repulsive force ``(F_x, F_y)`` of an active window.

    ``window`` is a ``w_s × w_s`` array of certainty counts centred on the vehicle; the
    force is in cell units (the thesis's d_x, d_y are cell distances).
    """
    size = window.shape[0]
    dx, dy = window_offsets(size)
    c_star = np.where(window >= threshold, window, 0).astype(float)
    d2 = dx * dx + dy * dy
    magnitude = detmath.exp_array(-d2 / size) * c_star                       # eq. 4.1
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.sqrt(d2)
        ux = np.where(d > 0, -dx / d, 0.0)                         # cell → vehicle
        uy = np.where(d > 0, -dy / d, 0.0)
    return np.array([np.sum(magnitude * ux), np.sum(magnitude * uy)])  # eq. 4.2


@dataclass(frozen=True, eq=False)
class VFFRecord:
    """``Decision.record`` of VFF: the active ``window`` of counts and the forces of eq.
    4.1–4.3 as (x, y) arrays: ``attraction`` F_a, ``repulsion`` F_r (cell units) and
    the resultant ``force`` F."""

    window: np.ndarray
    attraction: np.ndarray
    repulsion: np.ndarray
    force: np.ndarray


@register("vff")
class VFFPlanner:
    """Potential-field planner of eq. 4.1–4.3 (no histogram, no look-ahead)."""

    name = "vff"

    def __init__(self, config: Config) -> None:
        self.config = config
        self.forces = config.group(VFFConfig)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """VFF keeps no state between decisions and draws no random numbers."""

    def decide(self, observation: Observation) -> Decision:
        p, pose, grid = self.config.planner, observation.pose, observation.grid
        window = grid.window(pose.x, pose.y, p.window_cells)
        f_r = repulsive_force(window, grid.threshold)
        bearing = pose.bearing_to(observation.goal)
        f_a = self.forces.attraction * np.array([detmath.cos(bearing), detmath.sin(bearing)])
        f = f_a + self.forces.repulsion * f_r                          # eq. 4.3
        heading = detmath.atan2(f[1], f[0])
        speed = nominal_speed(heading, pose.yaw, self.config)
        return Decision(command=Command(heading=heading, speed=speed), direction=heading,
                        record=VFFRecord(window, f_a, f_r, f))
