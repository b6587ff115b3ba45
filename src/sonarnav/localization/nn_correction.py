"""Nearest-neighbour map correction (``localization.method = nn-correction``), as the
thesis's chapter 6 proposes: "an object association algorithm such as nearest neighbor
that associates previously discovered obstacles with obstacles currently being seen, then
inputs a pose correction so that the obstacles are aligned".

Dead reckoning (``dead_reckoning``) predicts; every ``localization.match_every`` returns,
the latest ``localization.window`` returns of both sonars are matched against the
vehicle's own map:

1. **Association.** Each return i was placed at the sensor position p_i along h_i with
   range r_i. Its obstacle is the nearest *sharp* cell — at least
   ``localization.sharp_votes`` votes, i.e. confirmed from several views, not the smear of
   one arc — inside its beam and within the gate ``localization.gate_m`` of r_i: the cell
   whose arc the return would vote (``kernels.nearest_in_beam``). A return the map cannot
   explain within the gate (a new obstacle, a spurious or missed echo) is not matched.
2. **Correction.** A rigid correction δ = (dx, dy, dθ) of the window's pose track about
   the vehicle's current position c moves each sensor to p_i' = c + R(dθ)(p_i − c) + d.
   The range the map predicts changes as ρ̂_i(δ) ≈ ρ̂_i + J_i δ with
   J_i = −[u_x, u_y, u·J⁹⁰(p_i − c)], u the unit vector from the sensor to the cell, and
   the matched returns weigh w_i = 1/σ_i² (σ = max(``localization.sigma_m``, 1 % of r)).
3. **Fusion, only where the geometry constrains it.** δ is the iterated extended Kalman
   update of the dead-reckoned prior (state x, y, ψ, gyro bias b; covariance P) with the
   information A = Σ w_i J_iᵀJ_i and b = Σ w_i J_iᵀ e_i (e_i = r_i − ρ̂_i):

       δ_{k+1} = (P⁻¹ + A)⁻¹ (b + A δ_k) = (I + P A)⁻¹ P (b + A δ_k),   P⁺ = (I + P A)⁻¹ P,

   re-associating at each of ``localization.iterations`` steps. A single straight wall
   makes every u the wall's normal n, so A = Σ w JᵀJ has rank one in (dx, dy) and the
   update moves the estimate along n only, leaving P unchanged along the wall; a corner
   constrains x and y; the spread of the returns' positions along the track (the lever
   p_i − c) constrains the yaw. Nothing is invented in a direction the returns do not see.

The window's stored returns move with the estimate, so the next match starts from the
corrected track. The map itself is not moved: the vehicle is brought back to the map it
has built.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.localization.base import estimator
from sonarnav.localization.dead_reckoning import DeadReckoning
from sonarnav.localization.kernels import match_sums, matmul, solve
from sonarnav.sensing.sonar import Beam
from sonarnav.types import Reading

RANGE_SIGMA_FRAC = 0.01     # the sonar's range noise (σ ≈ 1 % of the range, thesis §3.1)


@estimator("nn-correction")
class NearestNeighbourCorrection(DeadReckoning):
    """Dead reckoning corrected by matching the latest returns to the vehicle's own map
    (module docstring). ``matches`` counts the corrections applied."""

    name = "nn-correction"

    def __init__(self, config: Config) -> None:
        super().__init__(config)
        self.params = config.localization
        self.beam = Beam.from_config(config.sonar)
        self.window: deque[tuple[float, float, float, float]] = deque(
            maxlen=self.params.window)
        self.since = 0
        self.matches = 0

    def reset(self, rng: np.random.Generator, start) -> None:
        super().reset(rng, start)
        self.window.clear()
        self.since = 0
        self.matches = 0

    def correct(self, readings: Sequence[Reading], grid) -> None:
        """Keep the readings' returns; every ``match_every`` returns, match the window."""
        for r in readings:
            if math.isfinite(r.range_m) and r.range_m < self.beam.max_range_m:
                self.window.append((r.x, r.y, r.heading, r.range_m))
                self.since += 1
        if self.since >= self.params.match_every and len(self.window) >= self.params.min_returns:
            self.since = 0
            self._match(grid)

    def _match(self, grid) -> None:
        p = self.params
        if len(self.window) < p.min_returns:
            return
        xs, ys, hs, rs = (np.array(column) for column in zip(*self.window, strict=True))
        cx, cy = float(self.state4[0]), float(self.state4[1])
        P = self.P
        delta = np.zeros(4)
        posterior = P
        for _ in range(p.iterations):
            A3, b3, used, _ = match_sums(grid.counts, grid._grid_params, xs, ys, hs, rs, cx,
                                         cy, delta[0], delta[1], delta[2],
                                         self.beam._shape.tan_a, self.beam.max_half_width_m,
                                         p.gate_m, p.sigma_m, RANGE_SIGMA_FRAC, p.sharp_votes)
            if used < p.min_returns:
                return
            A = np.zeros((4, 4))
            A[:3, :3] = A3
            b = np.zeros(4)
            b[:3] = b3
            posterior = solve(np.eye(4) + matmul(P, A), P)
            delta = matmul(posterior, (b + matmul(A, delta[:, None])[:, 0])[:, None])[:, 0]
        self._apply(delta, cx, cy)
        self.P = 0.5 * (posterior + posterior.T)
        self.matches += 1

    def _apply(self, delta: np.ndarray, cx: float, cy: float) -> None:
        """Move the estimate by ``delta`` and the window's track with it, about (cx, cy)."""
        dx, dy, dtheta = (float(v) for v in delta[:3])
        self.state4[0] += dx
        self.state4[1] += dy
        self.state4[2] = math.pi - (math.pi - (self.state4[2] + dtheta)) % (2.0 * math.pi)
        self.state4[3] += float(delta[3])
        ct, st = detmath.cos(dtheta), detmath.sin(dtheta)
        self.window = deque(((cx + ct * (x - cx) - st * (y - cy) + dx,
                              cy + st * (x - cx) + ct * (y - cy) + dy, h + dtheta, r)
                             for x, y, h, r in self.window), maxlen=self.params.window)
