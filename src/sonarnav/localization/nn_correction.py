"""Nearest-neighbour map correction (``localization.method = nn-correction``), as the
thesis's chapter 6 proposes: "an object association algorithm such as nearest neighbor
that associates previously discovered obstacles with obstacles currently being seen, then
inputs a pose correction so that the obstacles are aligned".

Dead reckoning (``dead_reckoning``) predicts; every ``localization.match_every`` returns,
the latest ``localization.window`` returns of both sonars are matched against the
vehicle's own map (``kernels.match_sums``):

1. **Association.** A return of range r says that an obstacle lies somewhere across its
   beam at r, and nothing nearer. Its beam, laid on the vehicle's own map from the
   corrected sensor pose, sees first a surface of *sharp* cells — at least
   ``localization.sharp_votes`` votes, i.e. confirmed from several views, not the smear
   of one arc — whose nearest cell is m, at the range ρ̂ the map predicts: the distance
   to the line through the sharp cells round m, the middle of the one-cell band the grid
   votes a surface's returns on (``kernels.predicted_range``; m's own distance, the
   band's near edge, pulled every match towards the vehicle, by 15 mm on average with
   the true pose). The return is matched to m if ρ̂ lies within the gate
   ``localization.gate_m`` of r; not if the map sees nothing there, or something nearer
   than r − gate (a new obstacle, a spurious or a missed echo), or the surface at m at
   grazing incidence (more than 60° off its normal).
2. **Correction.** A rigid correction δ = (dx, dy, dθ) of the window's pose track about
   the vehicle's current position c moves each sensor with it. The residual is the range
   residual f = r − ρ̂; moving the sensor by t changes ρ̂ by −n·t / |n·u| (n the mapped
   surface's normal at m, from its sharp neighbours; a post or a corner: the direction to
   the sensor; u the beam from the sensor to m), so a move along a wall changes nothing
   and J = [n_x, n_y, lever] / |n·u|, the lever term n·J⁹⁰(p − c) only with
   ``localization.match_yaw``. Weights 1/σ² (σ = max(``localization.sigma_m``, 1 % of
   the range)), reduced beyond 1.5 σ (Huber). A return sits in ``window / match_every``
   windows, so each match counts it that share: no measurement is used more than once
   in all.
3. **Fusion, only where the geometry constrains it.** δ is the iterated extended Kalman
   update of the dead-reckoned prior (state x, y, ψ, gyro bias b, flow scale k;
   covariance P) with the
   information A = Σ w JᵀJ and b = Σ w Jᵀf:

       δ_{k+1} = (P⁻¹ + A)⁻¹ (b + A δ_k) = (I + P A)⁻¹ P (b + A δ_k),   P⁺ = (I + P A)⁻¹ P,

   re-associating at each of ``localization.iterations`` steps. A straight wall makes
   every n the same, so A has rank one in (dx, dy) and the update moves the estimate
   across the wall only, leaving P unchanged along it; a corner constrains x and y.
   Nothing is invented in a direction the returns do not see.

The yaw: over a window of about a second the returns' levers along the track (p − c) are
short, and the yaw they give is noisy (tenths of a degree to degrees per match); by
default (``localization.match_yaw`` off) the third column of J is left out, the returns
fix the position, and the yaw and the gyro's bias follow through the filter's
correlations as the position is corrected again and again, and so does the flow's scale
factor. ``match_yaw`` puts the lever term back.

The window's stored returns move with the estimate, so the next match starts from the
corrected track. The map itself is not moved: the vehicle is brought back to the map it
has built, so what error the map took in while it was built stays (no loop closure).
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
from sonarnav.localization.kernels import STATE, match_sums, matmul, solve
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
        cx, cy = float(self.mean[0]), float(self.mean[1])
        P = self.P
        delta = np.zeros(STATE)
        posterior = P
        for _ in range(p.iterations):
            A3, b3, used, _ = match_sums(grid.counts, grid._grid_params, xs, ys, hs, rs, cx,
                                         cy, delta[0], delta[1], delta[2],
                                         self.beam._shape.tan_a, self.beam.max_half_width_m,
                                         p.gate_m, p.sigma_m, RANGE_SIGMA_FRAC, p.sharp_votes,
                                         p.match_yaw)
            if used < p.min_returns:
                return
            # each return is matched in window / match_every windows: it counts that much
            # less in each, so that no measurement is used more than once in all
            share = min(1.0, p.match_every / p.window)
            A = np.zeros((STATE, STATE))
            A[:3, :3] = share * A3
            b = np.zeros(STATE)
            b[:3] = share * b3
            posterior = solve(np.eye(STATE) + matmul(P, A), P)
            delta = matmul(posterior, (b + matmul(A, delta[:, None])[:, 0])[:, None])[:, 0]
        self._apply(delta, cx, cy)
        self.P = 0.5 * (posterior + posterior.T)
        self.matches += 1

    def _apply(self, delta: np.ndarray, cx: float, cy: float) -> None:
        """Move the estimate by ``delta`` and the window's track with it, about (cx, cy)."""
        dx, dy, dtheta = (float(v) for v in delta[:3])
        self.mean[0] += dx
        self.mean[1] += dy
        self.mean[2] = math.pi - (math.pi - (self.mean[2] + dtheta)) % (2.0 * math.pi)
        self.mean[3:] += delta[3:]
        ct, st = detmath.cos(dtheta), detmath.sin(dtheta)
        self.window = deque(((cx + ct * (x - cx) - st * (y - cy) + dx,
                              cy + st * (x - cx) + ct * (y - cy) + dy, h + dtheta, r)
                             for x, y, h, r in self.window), maxlen=self.params.window)
