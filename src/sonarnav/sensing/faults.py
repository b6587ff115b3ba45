"""Sensor faults injected into the three sonars (``faults`` parameters).

``sonar_array(config)`` is the ``SonarArray`` of a flight: the healthy one when no fault
is configured (so a fault-free flight is unchanged, draw for draw), otherwise a
``FaultySonarArray`` that, from ``faults.onset_s`` on:

* **stuck sonar** — the forward or panning sonar reports ``stuck_range_m`` whatever it
  sees (a frozen echo timer);
* **dead pan servo** — the panning beam stays at ``pan_stuck_deg`` from forward; the
  servo's position feedback reports that angle, so measurements carry the true bearing;
* **dropout bursts** — bursts of ``dropout_burst_s`` start at random (Poisson, mean rate
  ``dropout_rate_hz``); during one, the forward and panning sonars return nothing (both,
  or the one that fires when they fire in turn);
* **cross-talk** — with probability ``crosstalk_p`` a horizontal sonar hears the other
  one's ping and reports the other beam's echo instead of its own (not when the sonars
  fire one after the other, ``SonarArray.alternate``);
* **failed downward sonar** — the altitude sonar returns nothing (nan).

Fault randomness comes from its own generator (``reset``), never from the flight's, so the
noise of the healthy readings is the same with and without faults.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav.config import Config, FaultConfig, SonarConfig
from sonarnav.geometry import Pose
from sonarnav.sensing.array import SonarArray
from sonarnav.types import Measurement


def sonar_array(config: Config) -> SonarArray:
    """The sonars of a flight with ``config``: faulty only if ``config.faults`` injects a
    fault."""
    if config.faults.any:
        return FaultySonarArray(config.sonar, config.faults)
    return SonarArray(config.sonar)


class FaultySonarArray(SonarArray):
    """A ``SonarArray`` with the faults of ``faults`` (see the module docstring).

    Call ``reset(rng)`` at the start of every episode: it draws the dropout bursts and
    cross-talk from ``rng``.
    """

    def __init__(self, config: SonarConfig, faults: FaultConfig) -> None:
        super().__init__(config)
        self.faults = faults
        self.rng = np.random.default_rng(0)
        self._burst_end_s = -math.inf
        self._next_burst_s = math.inf
        self._t_s = 0.0

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: fault randomness from ``rng``."""
        self.rng = rng
        self._burst_end_s = -math.inf
        self._next_burst_s = self._draw_gap(self.faults.onset_s)

    def _draw_gap(self, after_s: float) -> float:
        rate = self.faults.dropout_rate_hz
        return after_s + self.rng.exponential(1.0 / rate) if rate > 0 else math.inf

    def _active(self, t_s: float) -> bool:
        return t_s >= self.faults.onset_s

    def in_dropout(self, t_s: float) -> bool:
        """Whether a dropout burst covers time ``t_s`` (s); call with increasing times."""
        while t_s >= self._next_burst_s:
            self._burst_end_s = self._next_burst_s + self.faults.dropout_burst_s
            self._next_burst_s = self._draw_gap(self._burst_end_s)
        return t_s < self._burst_end_s

    def pan_angle(self, t_s: float) -> float:
        """Pan angle (rad): the sweep, or the dead servo's fixed angle after onset."""
        if self.faults.dead_pan and self._active(t_s):
            return math.radians(self.faults.pan_stuck_deg)
        return super().pan_angle(t_s)

    def measure(self, world, pose: Pose, t_s: float,
                rng: np.random.Generator) -> list[Measurement]:
        """Forward and panning measurements (``SonarArray.measure``) with the faults
        applied."""
        readings = super().measure(world, pose, t_s, rng)
        self._t_s = t_s
        if not self._active(t_s):
            return readings
        f = self.faults
        ranges = [r.range_m for r in readings]
        if f.crosstalk_p > 0 and not self.alternate:   # chained sonars cannot hear each other
            heard = self.rng.random(2) < f.crosstalk_p
            ranges = [ranges[1] if heard[0] else ranges[0],
                      ranges[0] if heard[1] else ranges[1]]
        if self.in_dropout(t_s):     # one reading or two (the sonars may fire in turn)
            ranges = [math.nan] * len(ranges)
        for i, reading in enumerate(readings):
            if f.stuck_sonar == reading.sonar:
                ranges[i] = f.stuck_range_m
        return [Measurement(r.t_s, r.sonar, r.bearing, value)
                for r, value in zip(readings, ranges, strict=True)]

    def read_altitude(self, altitude_m: float, rng: np.random.Generator) -> float:
        """Downward sonar (``SonarArray.read_altitude``); nan once it has failed (at the
        time of the last ``read``)."""
        measured = super().read_altitude(altitude_m, rng)
        if self.faults.downward_failed and self._active(self._t_s):
            return math.nan
        return measured
