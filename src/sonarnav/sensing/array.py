"""Sonar model of the LV-MaxSonar-EZ4, readings: noise and the three mounts (§2.2, §3.1).

* **Noise** (§3.1, "false returns or fails to receive a return"): Gaussian range noise,
  1 in quantisation, missed echoes and spurious returns (:func:`noisy_range`).
* **Mounts** (§2.2): one sonar fixed forward, one panning ±90° in front of the vehicle, one
  looking down for altitude (:class:`SonarArray`). All sonars sit at the vehicle centre.
  A measurement is reported in the body frame (``types.Measurement``); the vehicle places
  it on the pose it believes it has.

The beam and the noise-free echo are in ``sensing.sonar``.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav.config import SonarConfig
from sonarnav.geometry import Pose
from sonarnav.sensing.sonar import Beam, nearest_echo
from sonarnav.types import Measurement


def _quantise_clamp(r: float, config: SonarConfig) -> float:
    r = round(r / config.quantum_m) * config.quantum_m
    return min(max(r, config.min_range_m), config.max_range_m)


def noisy_range(true_range_m: float, config: SonarConfig, rng: np.random.Generator) -> float:
    """The range (m) a sonar reports for a noise-free nearest echo ``true_range_m`` (m).

    Exactly four draws are taken from ``rng`` on every call, in this order, whatever the
    outcome, so a seed gives the same stream of readings in any world:
    ``u_miss, u_spurious, u_uniform = rng.random(3)`` then ``z = rng.standard_normal()``.

    1. A real echo (``true_range_m`` finite) is missed if ``u_miss < p_miss`` (→ nan);
       otherwise it reads ``true + z·noise_frac·true``. No echo in range reads nan.
    2. If ``u_spurious < p_spurious`` a spurious return
       ``min + u_uniform·(max − min)`` replaces whatever step 1 gave.
    3. A return is quantised to ``quantum_m`` (1 in), then clamped to
       ``[min_range_m, max_range_m]`` (an obstacle closer than 6 in reads 6 in).
    """
    u_miss, u_spurious, u_uniform = rng.random(3)
    z = rng.standard_normal()
    if u_spurious < config.p_spurious:
        r = config.min_range_m + u_uniform * (config.max_range_m - config.min_range_m)
    elif math.isfinite(true_range_m) and u_miss >= config.p_miss:
        r = true_range_m * (1.0 + config.noise_frac * z)
    else:
        return math.nan
    return _quantise_clamp(r, config)


def pan_angle(t_s: float, config: SonarConfig) -> float:
    """Pan angle (rad) of the panning sonar relative to the body x axis at time ``t_s``
    (s): a triangular sweep at ``config.pan_rate_deg_s``, ``−pan_limit`` (right) at
    t = 0, 0 after half a sweep, ``+pan_limit`` (left) after one sweep, then back. The
    schedule the simulated servo follows and the one a companion sweeps a real servo
    along (``mavlink.pan``)."""
    limit = math.radians(config.pan_limit_deg)
    if limit == 0.0:
        return 0.0
    sweep_s = 2.0 * config.pan_limit_deg / config.pan_rate_deg_s
    phase = math.fmod(t_s / sweep_s, 2.0)
    if phase < 0:
        phase += 2.0
    return -limit + 2.0 * limit * (phase if phase <= 1.0 else 2.0 - phase)


class SonarArray:
    """The three sonars of the vehicle: forward, panning and downward (thesis §2.2).

    The forward sonar looks along the body x axis; the panning sonar sweeps
    ``±pan_limit_deg`` about it (:meth:`pan_angle`); the downward sonar measures
    altitude (:meth:`read_altitude`). The forward and panning sonars read together every
    ``period_s`` — or, with ``alternate`` set (chaining, the MaxSonar's cure for
    cross-talk), one after the other, each every second period.
    """

    def __init__(self, config: SonarConfig | None = None) -> None:
        self.config = config or SonarConfig()
        self.beam = Beam.from_config(self.config)
        self.alternate = False
        self._pings = 0

    @property
    def period_s(self) -> float:
        """Time between readings of one sonar (s)."""
        return self.config.period_s

    @property
    def sweep_s(self) -> float:
        """Duration (s) of one sweep of the panning sonar from one limit to the other."""
        return 2.0 * self.config.pan_limit_deg / self.config.pan_rate_deg_s

    def pan_angle(self, t_s: float) -> float:
        """Pan angle (rad) relative to the body x axis at time ``t_s`` (s)
        (``pan_angle``)."""
        return pan_angle(t_s, self.config)

    def measure(self, world, pose: Pose, t_s: float,
                rng: np.random.Generator) -> list[Measurement]:
        """Measurements of the forward and the panning sonar (in that order) flying at
        the true ``pose``, or of one of them in turn with ``alternate``.

        The echo is found in the true ``world`` (it needs only ``surface``:
        ``World.surface``, or anything :func:`nearest_echo` accepts); what comes out is
        what the sensor reports, in the body frame, with no pose. Draws from ``rng`` as
        :func:`noisy_range` does, forward first.
        """
        surface = world.surface
        measurements = []
        sonars: tuple[tuple[str, float], ...] = (("forward", 0.0), ("pan", self.pan_angle(t_s)))
        if self.alternate:
            sonars, self._pings = (sonars[self._pings % 2],), self._pings + 1
        for name, bearing in sonars:
            beam = Measurement(t_s, name, bearing, math.nan).placed(pose)
            true = nearest_echo(surface, pose.x, pose.y, beam.heading, self.beam)
            measurements.append(Measurement(t_s, name, bearing,
                                            noisy_range(true, self.config, rng)))
        return measurements

    def read_altitude(self, altitude_m: float, rng: np.random.Generator) -> float:
        """Downward sonar: ``altitude·(1 + noise_frac·z)`` (m), quantised and clamped.

        One draw ``z = rng.standard_normal()``; no misses or spurious returns (a floor
        is always a large, flat target).
        """
        z = rng.standard_normal()
        return _quantise_clamp(altitude_m * (1.0 + self.config.noise_frac * z), self.config)
