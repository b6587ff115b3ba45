"""Sonar model of the LV-MaxSonar-EZ4: beam, echoes, noise and the three mounts (thesis §2.2).

* **Beam** (§2.2): it expands with a half-angle of 30° from the centre line until it is
  2 ft (0.6096 m) wide, then stays 2 ft wide out to 20 ft (6.096 m); the minimum range is
  6 in. An obstacle anywhere inside this region elicits a return.
* **Echo**: the sonar reports the *nearest* obstacle anywhere inside the beam, not the
  obstacle along one ray (:func:`nearest_echo`).
* **Noise** (§3.1, "false returns or fails to receive a return"): Gaussian range noise,
  1 in quantisation, missed echoes and spurious returns (:func:`noisy_range`).
* **Mounts** (§2.2): one sonar fixed forward, one panning ±90° in front of the vehicle, one
  looking down for altitude (:class:`SonarArray`). All sonars sit at the vehicle centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from sonarnav.config import SonarConfig
from sonarnav.geometry import Pose, wrap_angle
from sonarnav.types import Reading


@dataclass(frozen=True)
class Beam:
    """Effective beam of one sonar (thesis §2.2).

    Parameters
    ----------
    half_angle : float
        Half-angle (rad) of the expanding cone near the sensor.
    max_width_m : float
        Full width (m) at which the cone stops expanding; the beam keeps this width.
    min_range_m, max_range_m : float
        Range limits (m) of the sensor.
    """

    half_angle: float
    max_width_m: float
    min_range_m: float
    max_range_m: float

    def __post_init__(self) -> None:
        if not 0 < self.half_angle < math.pi / 2:
            raise ValueError(f"Beam half_angle must be in (0, π/2) rad, got {self.half_angle!r}")
        if not (math.isfinite(self.max_width_m) and self.max_width_m > 0):
            raise ValueError(f"Beam max_width_m must be a positive number of metres, "
                             f"got {self.max_width_m!r}")
        if not 0 < self.min_range_m < self.max_range_m < math.inf:
            raise ValueError("Beam ranges must satisfy 0 < min_range_m < max_range_m < inf, "
                             f"got {self.min_range_m!r} and {self.max_range_m!r}")

    @classmethod
    def from_config(cls, config: SonarConfig) -> Beam:
        """The beam described by a :class:`~sonarnav.config.SonarConfig`."""
        return cls(config.half_angle, config.max_width_m, config.min_range_m,
                   config.max_range_m)

    @property
    def max_half_width_m(self) -> float:
        """Lateral half-width (m) of the constant-width part of the beam."""
        return 0.5 * self.max_width_m

    def half_width(self, r):
        """Lateral half-width (m) of the beam at forward distance ``r`` (m).

        ``min(r·tan(half_angle), max_width_m / 2)``; 0 for ``r <= 0``. Scalar or array.
        """
        r = np.clip(np.asarray(r, dtype=float), 0.0, None)
        out = np.minimum(r * math.tan(self.half_angle), self.max_half_width_m)
        if np.ndim(out) == 0:
            return float(out)
        return out

    def contains(self, dx, dy, heading: float, max_range: float | None = None):
        """Which points lie inside the beam, and how far they are.

        Parameters
        ----------
        dx, dy : float or ndarray, shape (...)
            Point positions relative to the sensor (m), ``map`` frame (broadcastable).
        heading : float
            Direction of the beam axis (rad, ``map`` frame).
        max_range : float, optional
            Range limit (m); defaults to ``max_range_m``.

        Returns
        -------
        mask : bool ndarray, shape (...)
            Forward distance ``f > 0``, ``|lateral| <= half_width(f)`` and ``rho <= max_range``.
        rho : float ndarray, shape (...)
            Euclidean distance (m) from the sensor.
        """
        limit = self.max_range_m if max_range is None else max_range
        dx = np.asarray(dx, dtype=float)
        dy = np.asarray(dy, dtype=float)
        c, s = math.cos(heading), math.sin(heading)
        forward = dx * c + dy * s
        lateral = dy * c - dx * s
        rho = np.hypot(dx, dy)
        half = np.minimum(forward * math.tan(self.half_angle), self.max_half_width_m)
        mask = (forward > 0) & (np.abs(lateral) <= half) & (rho <= limit)
        return mask, rho


def nearest_echo(tree_or_points, x: float, y: float, heading: float, beam: Beam) -> float:
    """Distance (m) to the nearest obstacle point anywhere inside the beam.

    Parameters
    ----------
    tree_or_points : scipy.spatial.cKDTree or ndarray, shape (N, 2)
        Obstacle surface points (m), ``map`` frame.
    x, y : float
        Sensor position (m).
    heading : float
        Beam axis (rad, ``map`` frame).
    beam : Beam

    Returns
    -------
    float
        The smallest Euclidean distance of a point inside the beam, ``math.inf`` if none.

    Notes
    -----
    With a tree, only the points in the smallest disc that encloses the beam are tested:
    the beam lies in the rectangle ``0 <= f <= R``, ``|lateral| <= w/2`` along its axis, so
    the disc is centred ``R/2`` ahead with radius ``hypot(R/2, w/2)`` (a quarter of the
    area of the disc of radius ``R`` around the sensor, same answer).
    """
    if isinstance(tree_or_points, cKDTree):
        reach = 0.5 * beam.max_range_m
        centre = (x + reach * math.cos(heading), y + reach * math.sin(heading))
        radius = math.hypot(reach, beam.max_half_width_m) + 1e-9
        index = tree_or_points.query_ball_point(centre, radius, return_sorted=False)
        if not index:
            return math.inf
        points = tree_or_points.data[index]
    else:
        points = np.asarray(tree_or_points, dtype=float)
        if points.ndim != 2 or points.shape[1] != 2:
            raise ValueError("nearest_echo: tree_or_points must be a cKDTree or an (N, 2) "
                             f"array of points, got an array of shape {points.shape}")
    mask, rho = beam.contains(points[:, 0] - x, points[:, 1] - y, heading)
    if not mask.any():
        return math.inf
    return float(rho[mask].min())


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


class SonarArray:
    """The three sonars of the vehicle: forward, panning and downward (thesis §2.2).

    The forward sonar looks along the body x axis; the panning sonar sweeps
    ``±pan_limit_deg`` about it (:meth:`pan_angle`); the downward sonar measures
    altitude (:meth:`read_altitude`). The forward and panning sonars read together every
    ``period_s``.
    """

    def __init__(self, config: SonarConfig | None = None) -> None:
        self.config = config or SonarConfig()
        self.beam = Beam.from_config(self.config)

    @property
    def period_s(self) -> float:
        """Time between readings of one sonar (s)."""
        return self.config.period_s

    @property
    def sweep_s(self) -> float:
        """Duration (s) of one sweep of the panning sonar from one limit to the other."""
        return 2.0 * self.config.pan_limit_deg / self.config.pan_rate_deg_s

    def pan_angle(self, t_s: float) -> float:
        """Pan angle (rad) relative to the body x axis at time ``t_s`` (s).

        A triangular sweep at ``pan_rate_deg_s``: ``−pan_limit`` (right) at t = 0,
        0 after half a sweep, ``+pan_limit`` (left) after one sweep, then back.
        """
        limit = math.radians(self.config.pan_limit_deg)
        if limit == 0.0:
            return 0.0
        phase = math.fmod(t_s / self.sweep_s, 2.0)
        if phase < 0:
            phase += 2.0
        return -limit + 2.0 * limit * (phase if phase <= 1.0 else 2.0 - phase)

    def read(self, world, pose: Pose, t_s: float, rng: np.random.Generator) -> list[Reading]:
        """Readings of the forward and the panning sonar (in that order) at ``pose``.

        ``world`` needs only ``obstacle_tree`` (a cKDTree of obstacle surface points, m).
        Draws from ``rng`` as :func:`noisy_range` does, forward first.
        """
        tree = world.obstacle_tree
        readings = []
        for name, heading in (("forward", pose.yaw),
                              ("pan", wrap_angle(pose.yaw + self.pan_angle(t_s)))):
            true = nearest_echo(tree, pose.x, pose.y, heading, self.beam)
            readings.append(Reading(t_s, name, pose.x, pose.y, heading,
                                    noisy_range(true, self.config, rng), true))
        return readings

    def read_altitude(self, altitude_m: float, rng: np.random.Generator) -> float:
        """Downward sonar: ``altitude·(1 + noise_frac·z)`` (m), quantised and clamped.

        One draw ``z = rng.standard_normal()``; no misses or spurious returns (a floor
        is always a large, flat target).
        """
        z = rng.standard_normal()
        return _quantise_clamp(altitude_m * (1.0 + self.config.noise_frac * z), self.config)
