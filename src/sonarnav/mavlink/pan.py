"""The pan servo of a panning sonar read over serial: the companion sweeps it, and so
knows where the beam pointed for each reading.

The EZ4's serial output carries a range and nothing else. Over MAVLink the panning
sonar's angle comes in its ``DISTANCE_SENSOR``'s quaternion; read over serial, the angle
must come from whoever moves the servo. Here the companion moves it, through the
autopilot's servo outputs, along the sweep the simulated servo follows
(``sensing.array.pan_angle``: ±``sonar.pan_limit_deg`` at ``sonar.pan_rate_deg_s``,
−limit at time 0 of the vehicle's clock), one command every ``sonar.period_s``:

* ``servo`` (ArduPilot): ``COMMAND_LONG`` ``MAV_CMD_DO_SET_SERVO``, param1 the servo
  output (``SERVOn``, whose ``SERVOn_FUNCTION`` must be 0, "Disabled"), param2 the pulse
  width in whole µs: ``pwm_right_us`` at −limit (right), ``pwm_left_us`` at +limit
  (left), linear between.
* ``actuator`` (PX4): ``COMMAND_LONG`` ``MAV_CMD_DO_SET_ACTUATOR``, the output given the
  function "Peripheral via Actuator Set N" (N = ``output``, 1–6) set to −1 at −limit, +1
  at +limit, linear between; the other five params NaN (unchanged), param7 0.

A reading is given the angle of the newest command sent at least ``lag_s`` before it
(the servo's response: the pulse train's period and its travel; measure it on the
vehicle), the angle that command's whole-µs pulse or value stands for; a reading with no
such command (the first ``lag_s`` of the sweep) has no known angle and is dropped by the
companion. Nothing here holds state beyond one ``PanSweep``'s recent commands.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from sonarnav.config import SonarConfig
from sonarnav.sensing.array import pan_angle

COMMANDS = ("servo", "actuator")
PWM_RANGE_US = (500, 2500)    # pulse widths a hobby servo takes
ACTUATOR_SETS = 6             # PX4's "Peripheral via Actuator Set 1 … 6"
HISTORY = 64                  # commands kept to find a reading's angle (3 s at 20 Hz)
DO_SET_SERVO = 183            # MAV_CMD_DO_SET_SERVO
DO_SET_ACTUATOR = 187         # MAV_CMD_DO_SET_ACTUATOR


class PanServoError(ValueError):
    """A pan servo that cannot be: ``field`` names the ``PanServo`` field at fault."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class PanServo:
    """Where the pan servo hangs and how it is driven (module docstring)."""

    output: int
    command: str = "servo"
    pwm_right_us: int = 1000
    pwm_left_us: int = 2000
    lag_s: float = 0.02

    def __post_init__(self) -> None:
        if self.command not in COMMANDS:
            raise PanServoError("command", "pan servo command must be one of "
                                f"{', '.join(COMMANDS)}, got {self.command!r}")
        top = ACTUATOR_SETS if self.command == "actuator" else 32
        if not 1 <= self.output <= top:
            raise PanServoError("output", f"pan {self.command} output must be 1 … {top}, "
                                f"got {self.output!r}")
        lo, hi = PWM_RANGE_US
        for name in ("pwm_right_us", "pwm_left_us"):
            if not lo <= getattr(self, name) <= hi:
                raise PanServoError(name, f"pan servo pulse widths must be {lo} … {hi} "
                                    f"µs, got {getattr(self, name)!r}")
        if self.pwm_right_us == self.pwm_left_us:
            raise PanServoError("pwm_left_us", "pan servo pulse widths at the two ends "
                                f"must differ, both are {self.pwm_right_us} µs")
        if not 0 <= self.lag_s < 1:
            raise PanServoError("lag_s", f"pan servo lag must be 0 … 1 s, got "
                                f"{self.lag_s!r}")

    def value(self, angle: float, limit: float) -> float:
        """What the command carries for ``angle`` (rad) with the sweep's ``limit`` (rad):
        the pulse width (whole µs) or the actuator value (−1 … 1)."""
        share = 0.0 if limit == 0 else max(-1.0, min(1.0, angle / limit))  # −1 right, +1 left
        if self.command == "actuator":
            return share
        mid = 0.5 * (self.pwm_right_us + self.pwm_left_us)
        return float(round(mid + 0.5 * share * (self.pwm_left_us - self.pwm_right_us)))

    def angle(self, value: float, limit: float) -> float:
        """The angle (rad) a command's ``value`` stands for (``value``'s inverse)."""
        if self.command == "actuator":
            return value * limit
        mid = 0.5 * (self.pwm_right_us + self.pwm_left_us)
        return (value - mid) / (0.5 * (self.pwm_left_us - self.pwm_right_us)) * limit

    def message(self, mav, target: tuple[int, int], value: float):
        """The ``COMMAND_LONG`` that sets the servo to ``value``, for the autopilot
        ``target`` (system, component)."""
        if self.command == "actuator":
            params = [math.nan] * ACTUATOR_SETS
            params[self.output - 1] = value
            return mav.command_long_encode(*target, DO_SET_ACTUATOR, 0, *params, 0.0)
        return mav.command_long_encode(*target, DO_SET_SERVO, 0, float(self.output), value,
                                       0.0, 0.0, 0.0, 0.0, 0.0)


class PanSweep:
    """The commands of one flight's sweep: ``due(t_ms)``, ``command(t_ms)`` (the value
    to send now, remembered) and ``angle_at(t_ms)`` (a reading's angle, or None)."""

    def __init__(self, servo: PanServo, sonar: SonarConfig) -> None:
        self.servo, self.sonar = servo, sonar
        self.limit = math.radians(sonar.pan_limit_deg)
        self.period_ms = max(1, round(sonar.period_s * 1000.0))
        self.lag_ms = round(servo.lag_s * 1000.0)
        self.sent: deque[tuple[int, float]] = deque(maxlen=HISTORY)
        self.next_ms = 0

    def due(self, t_ms: int) -> bool:
        """Whether a command falls due at the vehicle's time ``t_ms`` (ms)."""
        return t_ms >= self.next_ms

    def command(self, t_ms: int) -> float:
        """The value of the sweep's angle at ``t_ms`` (ms), remembered as sent then; the
        next falls due a sonar period later."""
        value = self.servo.value(pan_angle(t_ms / 1000.0, self.sonar), self.limit)
        self.sent.append((t_ms, self.servo.angle(value, self.limit)))
        self.next_ms = max(self.next_ms, t_ms - t_ms % self.period_ms) + self.period_ms
        return value

    def angle_at(self, t_ms: int) -> float | None:
        """The angle (rad) of the newest command sent at least the lag before ``t_ms``
        (ms); None if there is none."""
        for sent_ms, angle in reversed(self.sent):
            if sent_ms <= t_ms - self.lag_ms:
                return angle
        return None
