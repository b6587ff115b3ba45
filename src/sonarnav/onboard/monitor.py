"""The on-board sensor monitor: detect sonar faults from the readings and degrade safely.

The monitor sees only what the vehicle sees (the readings, the pan feedback, the altitude
sonar, its own map and pose) — never the truth or the injected fault. It sits between the
sonars and the certainty grid (``filter``) and between the planner and the vehicle
(``limit``); the planners are unchanged. What it detects, and what it does:

* **stuck sonar** — ``STUCK_READINGS`` identical finite ranges in a row while the beam
  moved past anything it could have kept seeing (the sonar travelled ``STUCK_MOVE_M``, or
  its heading spanned ``STUCK_TURN_DEG``, well over the 60° beam: a wide beam yawing in
  a corner keeps the same nearest echo over its whole width): the sonar is quarantined
  (its readings no longer reach the grid);
* **dead pan servo** — over the last ``PAN_WINDOW`` readings the pan feedback moved less
  than ``PAN_STILL_DEG`` while the commanded sweep moved more than ``PAN_SWEEP_DEG``;
* **dropout burst** — a burst silences both horizontal sonars at once, so it is counted
  over the ticks in which neither of them returned: ``DROPOUT_READINGS`` readings without
  a return against an occupied cell of the map on the beam within range, with no return
  of either sonar in between: the vehicle hovers until a sonar returns again (and
  ``DROPOUT_HOLD_S`` after), and from then on the readings of a tick in which neither
  sonar returned are dropped — such silence proves nothing, and would erase the map and
  declare unexplored space free. A silent sonar whose partner hears echoes in the same
  tick is trusted as before: it is no burst, and distrusting it would leave every stale
  cell on the map for good (and, counted as a dropout, hold the vehicle at it);
* **cross-talk** — of the last ``CROSSTALK_WINDOW`` reading pairs whose beams do not
  overlap, ``CROSSTALK_COINCIDENT`` or more report the same range: from then on the
  sonars fire one after the other (``alternate``: each at half rate, neither can hear
  the other);
* **silent downward sonar** — ``ALTITUDE_READINGS`` altitude readings in a row without
  a return: the vehicle lands in place and the episode ends with outcome ``failsafe``.

While any fault is detected, the commanded speed is capped at ``DEGRADED_SPEED`` of the
maximum; with the panning sonar lost (dead servo or quarantined), the vehicle also stops
every ``LOOK_EVERY_S`` of flight to yaw ``±LOOK_DEG`` and look with the forward sonar.
With both horizontal sonars quarantined it lands in place (``failsafe``).

The thresholds make a detection in a healthy flight practically impossible (a missed echo
has probability ``sonar.p_miss``; five in a row about 3e-9), so without faults the
monitor passes every reading and command through unchanged.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import Pose, angle_diff, wrap_angle
from sonarnav.sensing.array import SonarArray
from sonarnav.types import Command, Reading, VehicleState

STUCK_READINGS, STUCK_MOVE_M, STUCK_TURN_DEG = 30, 0.5, 150.0
PAN_WINDOW, PAN_STILL_DEG, PAN_SWEEP_DEG = 20, 1.0, 10.0
DROPOUT_READINGS, DROPOUT_HOLD_S = 5, 0.5
CROSSTALK_WINDOW, CROSSTALK_COINCIDENT = 40, 10
ALTITUDE_READINGS = 10
DEGRADED_SPEED = 0.5
LOOK_EVERY_S, LOOK_DEG = 4.0, 60.0


@dataclass(frozen=True)
class Detection:
    """A fault the monitor found: time (s), sonar ("forward", "pan", "both", "down") and
    what ("stuck", "pan-dead", "dropout", "crosstalk", "silent")."""

    t_s: float
    sonar: str
    what: str


class _Run:
    """A run of identical finite ranges of one sonar and how far its beam moved."""

    def __init__(self) -> None:
        self.range_m = math.nan
        self.count = 0
        self.start: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.turn = (0.0, 0.0)     # least and greatest heading change in the run (rad)
        self.moved = False

    def add(self, reading: Reading) -> int:
        """Count ``reading`` into the run; returns the run's length if the beam moved
        during it, else 0."""
        if math.isfinite(reading.range_m) and reading.range_m == self.range_m:
            self.count += 1
            x0, y0, h0 = self.start
            turned = angle_diff(reading.heading, h0)
            self.turn = (min(self.turn[0], turned), max(self.turn[1], turned))
            self.moved = self.moved or (
                detmath.hypot(reading.x - x0, reading.y - y0) >= STUCK_MOVE_M
                or self.turn[1] - self.turn[0] >= math.radians(STUCK_TURN_DEG))
        else:
            self.range_m, self.count, self.moved = reading.range_m, 1, False
            self.start, self.turn = (reading.x, reading.y, reading.heading), (0.0, 0.0)
        return self.count if self.moved else 0


class SensorMonitor:
    """Detects sonar faults and degrades the flight (see the module docstring).

    ``reset()`` at the start of each episode; per sonar tick ``filter(readings, pose,
    grid, t_s)`` then ``altitude_ok(measured)``; per decision ``limit(command, state,
    t_s)``. ``landed`` turns True when the vehicle must land in place.
    """

    def __init__(self, config: Config) -> None:
        self.config = config
        self.sweep = SonarArray(config.sonar)     # the commanded pan sweep
        self.reset()

    def reset(self) -> None:
        """Forget everything: a new episode."""
        self.runs = {"forward": _Run(), "pan": _Run()}
        self.quarantined: set[str] = set()
        self.pan_feedback: deque[tuple[float, float]] = deque(maxlen=PAN_WINDOW)
        self.pan_dead = False
        self.expected_silent = 0           # silent readings against a mapped echo since
        self.hold_until_s = -math.inf      # ... the last return of either sonar
        self.flaky = False                 # a dropout has been seen: silence is distrusted
        self.pairs: deque[bool] = deque(maxlen=CROSSTALK_WINDOW)
        self.crosstalk = False
        self.altitude_silent = 0
        self.landed = False
        self.detections: list[Detection] = []
        self._look: tuple[float, float] | None = None      # (start time, heading)
        self._flown_s = 0.0

    @property
    def degraded(self) -> bool:
        """Whether any fault has been detected."""
        return bool(self.detections)

    def _detect(self, t_s: float, sonar: str, what: str) -> None:
        self.detections.append(Detection(t_s, sonar, what))

    # ------------------------------------------------------------------ readings
    def filter(self, readings: list[Reading], pose: Pose, grid, t_s: float) -> list[Reading]:
        """The readings that may update the certainty ``grid`` at time ``t_s`` (s)."""
        for reading in readings:
            if reading.sonar in self.runs and reading.sonar not in self.quarantined \
                    and self.runs[reading.sonar].add(reading) >= STUCK_READINGS:
                self.quarantined.add(reading.sonar)
                self._detect(t_s, reading.sonar, "stuck")
            if reading.sonar == "pan":
                self._watch_pan(wrap_angle(reading.heading - pose.yaw), t_s)
        if len(self.quarantined) == 2 and not self.landed:
            self.landed = True
            self._detect(t_s, "both", "stuck")
        self._watch_crosstalk(readings)
        silent = self._watch_dropouts(readings, grid, t_s)
        distrust = self.flaky and silent
        return [r for r in readings if r.sonar not in self.quarantined
                and not (distrust and not math.isfinite(r.range_m))]

    @property
    def alternate(self) -> bool:
        """Whether the horizontal sonars must fire one after the other (cross-talk)."""
        return self.crosstalk

    def _watch_pan(self, feedback: float, t_s: float) -> None:
        self.pan_feedback.append((feedback, self.sweep.pan_angle(t_s)))
        if self.pan_dead or len(self.pan_feedback) < PAN_WINDOW:
            return
        seen = [f for f, _ in self.pan_feedback]
        commanded = [c for _, c in self.pan_feedback]
        if (max(seen) - min(seen) < math.radians(PAN_STILL_DEG)
                and max(commanded) - min(commanded) > math.radians(PAN_SWEEP_DEG)):
            self.pan_dead = True
            self._detect(t_s, "pan", "pan-dead")

    def _watch_crosstalk(self, readings: list[Reading]) -> None:
        """Record whether this tick's forward and pan ranges coincide with beams apart."""
        by_name = {r.sonar: r for r in readings}
        forward, pan = by_name.get("forward"), by_name.get("pan")
        if forward is None or pan is None or self.crosstalk:
            return
        apart = abs(angle_diff(pan.heading, forward.heading)) > 2 * self.config.sonar.half_angle
        if not (apart and math.isfinite(forward.range_m) and math.isfinite(pan.range_m)):
            return
        self.pairs.append(abs(forward.range_m - pan.range_m)
                          <= 1.5 * self.config.sonar.quantum_m)
        if sum(self.pairs) >= CROSSTALK_COINCIDENT:
            self.crosstalk = True
            self._detect(forward.t_s, "both", "crosstalk")

    def _watch_dropouts(self, readings: list[Reading], grid, t_s: float) -> bool:
        """Watch for a dropout burst; returns whether this tick is silent: it has a
        reading of a horizontal sonar in use and none of them returned.

        A burst silences both sonars, so a return of either one ends the count and any
        hold: a sonar that stays silent while the other one hears echoes is looking at
        open space (or the map is wrong there), and its silence is trusted.
        """
        watched = [r for r in readings
                   if r.sonar in ("forward", "pan") and r.sonar not in self.quarantined]
        if not watched:
            return False
        if any(math.isfinite(r.range_m) for r in watched):
            self.expected_silent = 0
            return False
        self.expected_silent += sum(
            _mapped_echo(grid, r, self.config.sonar.max_range_m) for r in watched)
        if self.expected_silent >= DROPOUT_READINGS:
            if t_s >= self.hold_until_s:
                self._detect(t_s, "both", "dropout")
            self.hold_until_s = t_s + DROPOUT_HOLD_S
            self.flaky = True
        return True

    def altitude_ok(self, measured_m: float, t_s: float) -> bool:
        """Count a downward reading; False (and ``landed``) once it has been silent for
        ``ALTITUDE_READINGS`` readings. A silent reading is never used."""
        if math.isfinite(measured_m):
            self.altitude_silent = 0
            return True
        self.altitude_silent += 1
        if self.altitude_silent >= ALTITUDE_READINGS and not self.landed:
            self.landed = True
            self._detect(t_s, "down", "silent")
        return False

    # ------------------------------------------------------------------ commands
    def limit(self, command: Command, state: VehicleState, t_s: float, dt_s: float) -> Command:
        """The planner's ``command`` made safe for what has been detected (unchanged
        without a detection); ``dt_s`` is the decision period (s)."""
        if not self.degraded:
            return command
        if self.landed or t_s < self.hold_until_s:
            return Command(heading=state.yaw, speed=0.0)
        pan_lost = self.pan_dead or "pan" in self.quarantined
        if pan_lost:
            look = self._look_command(state, t_s, dt_s)
            if look is not None:
                return look
        cap = DEGRADED_SPEED * self.config.vehicle.max_speed_mps
        return Command(heading=command.heading, speed=min(command.speed, cap))

    def _look_command(self, state: VehicleState, t_s: float, dt_s: float) -> Command | None:
        """Every ``LOOK_EVERY_S`` of flight: hover and yaw ``+LOOK_DEG``, then
        ``-LOOK_DEG``, then back, so the forward sonar sweeps what the pan no longer can."""
        if self._look is None:
            self._flown_s += dt_s
            if self._flown_s < LOOK_EVERY_S:
                return None
            self._look, self._flown_s = (t_s, state.yaw), 0.0
        started, heading = self._look
        quarter = math.radians(LOOK_DEG) / self.config.vehicle.max_yaw_rate + 0.4
        phase = (t_s - started) / quarter
        if phase >= 4:
            self._look = None
            return None
        offset = (1, 1, -1, 0)[int(phase)] * math.radians(LOOK_DEG)
        return Command(heading=wrap_angle(heading + offset), speed=0.0)


def _mapped_echo(grid, reading: Reading, max_range_m: float) -> bool:
    """Whether the map holds an occupied cell on the beam's centre line within range."""
    geometry = grid.geometry
    steps = max(1, int(max_range_m / (geometry.resolution / 2)))
    r = (0.5 + 0.5 * np.arange(steps)) * geometry.resolution
    xs = reading.x + r * detmath.cos(reading.heading)
    ys = reading.y + r * detmath.sin(reading.heading)
    ix, iy = geometry.world_to_cell(xs, ys)
    inside = geometry.contains_cell(ix, iy)
    return bool((grid.counts[iy[inside], ix[inside]] >= grid.threshold).any())
