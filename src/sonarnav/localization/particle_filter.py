"""A particle filter on the vehicle's own map (``localization.method = particle-filter``):
the established reference the thesis's nearest-neighbour correction is measured against
(Monte Carlo localisation, Thrun, Burgard and Fox, *Probabilistic Robotics*, ch. 8, here
on the map the vehicle builds as it flies).

``localization.particles`` particles, each a pose with its own gyro bias and flow scale
(x, y, ψ, b, k, as ``dead_reckoning``'s state), start at the known take-off pose with b
and k drawn from the sensors' specification (``odometry``: σ ``gyro_bias_deg_s``, k
uniform in 1 ± ``scale_error_frac``):

1. **Prediction** (``pf_kernels.propagate``): every odometry sample moves each particle
   with its own draw of the sensors' noise, so the cloud spreads as dead reckoning's
   covariance grows.
2. **Weighing** (``pf_kernels.weigh``): each return is laid from every particle's pose as
   the vehicle placed it from the estimate (same bearing from the body) and compared
   with the range its beam sees on the map: the nearest sharp cell
   (``localization.sharp_votes``), as ``nn-correction`` matches, a truncated Gaussian in
   the range residual (σ ``localization.pf_sigma_m``, at least 1 % of the range; beyond
   ``localization.pf_gate_m``, a constant: an echo the map cannot explain costs a
   particle no more than that). σ is wider than a range's own noise, as AMCL's
   ``laser_sigma_hit`` (0.2 m) is: the returns of a window share the map's errors, and
   weighing them as independent makes the cloud collapse onto a wrong bias. The
   log-weights of ``localization.pf_every`` returns are added at once.
3. **Resampling** (``pf_kernels.resample``), systematic, once the effective sample size
   falls below half the particles. No roughening: jittering the copies (in the pose, or
   in b and k) let the yaw wander on the weak constraint a 1 s window gives and doubled
   the error of a 160 s patrol (``docs/concepts/localization.md``); the odometry noise
   of each particle's own draws keeps the cloud spread.

The estimate is the weighted mean (the yaw its circular mean) and its covariance the
particles' weighted covariance (``pf_kernels.moments``). The vehicle's map is built on
the estimate, so, as with ``nn-correction``, the filter keeps the vehicle on the map it
has built; it cannot undo error the map took in while it was built (no loop closure).
Randomness comes only from the generator given to ``reset``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sonarnav.config import Config
from sonarnav.localization.base import estimator
from sonarnav.localization.dead_reckoning import START_XY_SIGMA, START_YAW_SIGMA
from sonarnav.localization.nn_correction import RANGE_SIGMA_FRAC
from sonarnav.localization.pf_kernels import moments, normalised, propagate, resample, weigh
from sonarnav.sensing.sonar import Beam
from sonarnav.types import OdometrySample, Reading, VehicleState


@estimator("particle-filter")
class ParticleFilter:
    """Monte Carlo localisation on the vehicle's own map (module docstring)."""

    name = "particle-filter"

    def __init__(self, config: Config) -> None:
        self.sensors = config.odometry.values()
        self.params = config.localization
        self.beam = Beam.from_config(config.sonar)
        self.reset(np.random.default_rng(0), VehicleState(0.0, 0.0, 0.0))

    def reset(self, rng: np.random.Generator, start: VehicleState) -> None:
        n, s = self.params.particles, self.sensors
        self.rng = rng
        self.particles = np.empty((n, 5))
        self.particles[:, 0] = start.x + START_XY_SIGMA * rng.standard_normal(n)
        self.particles[:, 1] = start.y + START_XY_SIGMA * rng.standard_normal(n)
        self.particles[:, 2] = start.yaw + START_YAW_SIGMA * rng.standard_normal(n)
        self.particles[:, 3] = math.radians(s.gyro_bias_deg_s) * rng.standard_normal(n)
        self.particles[:, 4] = 1.0 + s.scale_error_frac * (2.0 * rng.random(n) - 1.0)
        self.log_w = np.zeros(n)
        self.pending: list[tuple[np.ndarray, np.ndarray, np.ndarray, float]] = []
        self.resamples = 0
        self._mean, self._cov = moments(self.particles, np.full(n, 1.0 / n))
        self._forward, self._yaw_rate = start.speed, start.yaw_rate
        self._altitude = start.altitude

    def predict(self, sample: OdometrySample) -> None:
        s = self.sensors
        sv = s.velocity_noise_frac * sample.forward_mps
        sigma_v = math.sqrt(sv * sv + s.velocity_noise_floor_mps * s.velocity_noise_floor_mps)
        walk = math.radians(s.gyro_walk_deg_s_sqrt_s) * math.sqrt(sample.dt_s)
        noise = self.rng.standard_normal((self.particles.shape[0], 4))
        propagate(self.particles, sample.forward_mps, sample.left_mps, sample.yaw_rate,
                  sample.dt_s, noise, sigma_v, math.radians(s.gyro_noise_deg_s), walk)
        self._forward, self._yaw_rate = sample.forward_mps, sample.yaw_rate
        self._update_moments()

    def correct(self, readings: Sequence[Reading], grid) -> None:
        """Lay each return from every particle; weigh every ``pf_every`` returns."""
        yaw = self._mean[2]
        for r in readings:
            if not (math.isfinite(r.range_m) and r.range_m < self.beam.max_range_m):
                continue
            bearing = r.heading - yaw            # the beam from the body, as placed
            self.pending.append((self.particles[:, 0].copy(), self.particles[:, 1].copy(),
                                 self.particles[:, 2] + bearing, r.range_m))
        if len(self.pending) >= self.params.pf_every:
            self._weigh(grid)

    def _weigh(self, grid) -> None:
        p = self.params
        xs, ys, hs, rs = zip(*self.pending, strict=True)
        self.pending = []
        weigh(grid.counts, grid._grid_params, np.array(xs), np.array(ys), np.array(hs),
              np.array(rs), self.beam._shape.tan_a, self.beam.max_half_width_m,
              p.pf_gate_m, p.pf_sigma_m, RANGE_SIGMA_FRAC, p.sharp_votes, self.log_w)
        w, effective = normalised(self.log_w)
        if effective < 0.5 * w.size:
            u0 = self.rng.random() / w.size
            self.particles = resample(self.particles, w, u0)
            self.log_w = np.zeros(w.size)
            self.resamples += 1
        self._update_moments()

    def _update_moments(self) -> None:
        w, _ = normalised(self.log_w)
        self._mean, self._cov = moments(self.particles, w)

    def hold_altitude(self, altitude_m: float) -> None:
        """The altitude the downward sonar measured (m): part of the state it reports."""
        self._altitude = altitude_m

    @property
    def state(self) -> VehicleState:
        x, y, yaw, b, k = (float(v) for v in self._mean)
        return VehicleState(x, y, yaw, self._forward * k, self._altitude,
                            self._yaw_rate - b)

    @property
    def covariance(self) -> np.ndarray:
        return self._cov.copy()
