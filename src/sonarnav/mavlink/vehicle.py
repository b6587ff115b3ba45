"""The simulator as a MAVLink vehicle (``sonarnav sim --mavlink``).

``MavlinkVehicle`` is the ``Simulator`` — world, true state, sonars, odometry, physics
and end conditions, all on this side — with a ``WireAutopilot`` in place of the on-board
stack: whatever the simulator hands the stack (sonar measurements, the downward range,
each tick's odometry) is sent as MAVLink (``wire``), and the command it flies comes from
the setpoints received. Only sensor data crosses the wire; the truth stays here.

The vehicle sends its ``HEARTBEAT`` (``MAV_TYPE_QUADROTOR``, ``MAV_AUTOPILOT_GENERIC``,
custom mode ``OFFBOARD`` in spirit: it is airborne from the start and flies setpoints)
once per simulated second, and hovers when no setpoint came for 0.5 s (PX4's
offboard-loss default, ``COM_OF_LOSS_T``). ``COMMAND_LONG`` arm/disarm and mode
commands are acknowledged and counted; they change nothing.

Lockstep (``lockstep=True``), the handshake that makes a flight deterministic: each tick
ends with a ``TIMESYNC`` request (``tc1 = 0``, ``ts1`` = the tick's simulated time in
ns) after the tick's sensor messages; the vehicle then reads messages — applying the
setpoints among them — until the companion's ``TIMESYNC`` answer with that ``ts1``, and
only then moves. The companion answers after it has handled everything before the
request (and decided, if a decision was due, sending its setpoint first). Without
lockstep the vehicle keeps real time and never waits.
"""

from __future__ import annotations

import math
import time
from collections import Counter

import numpy as np

from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.mavlink import wire
from sonarnav.mavlink.link import VEHICLE_ID, Link, mavlink
from sonarnav.sim.conditions import Collision, TimeLimit, standard_conditions
from sonarnav.sim.simulator import Simulator
from sonarnav.types import Belief, Command, OdometrySample, VehicleState

SETPOINT_TIMEOUT_S = 0.5
ENDED = mavlink.MAV_STATE_POWEROFF


class LinkLost(RuntimeError):
    """No answer from the companion within the link timeout."""


class WireAutopilot:
    """The on-board stack as the vehicle sees it: a MAVLink link. It is handed what the
    ``Simulator`` hands an ``Autopilot`` and sends it; it believes nothing itself."""

    monitor = None
    alternate = False

    def __init__(self, link: Link, config: Config) -> None:
        self.link, self.config = link, config
        self.start = VehicleState(0.0, 0.0, 0.0)

    def reset(self, rng, start: VehicleState, goal, grid, estimator_rng) -> None:
        """Take-off: the known start pose, once, at time 0."""
        self.start = start
        for msg in wire.pose_messages(self.link.mav, 0.0, start):
            self.link.send(msg)

    @property
    def belief(self) -> Belief:
        """Unknown here (the companion's): the start, for the simulator's bookkeeping."""
        return Belief(self.start, self.start.pose)

    @property
    def state(self) -> VehicleState:
        return self.start

    def on_odometry(self, sample: OdometrySample) -> None:
        mav = self.link.mav
        if sample.fix is not None:
            for msg in wire.pose_messages(mav, sample.t_s, sample.fix):
                self.link.send(msg)
        else:
            self.link.send(wire.odometry_message(mav, sample))

    def on_measurements(self, measurements, t_s: float):
        for m in measurements:
            self.link.send(wire.distance_sensor(self.link.mav, m.t_s, m.sonar, m.bearing,
                                                m.range_m, self.config.sonar))
        return [], []

    def on_altitude(self, measured_m: float, t_s: float) -> bool:
        self.link.send(wire.distance_sensor(self.link.mav, t_s, "down", 0.0, measured_m,
                                            self.config.sonar))
        # the altitude loop is the vehicle's own: it uses any finite downward reading
        return math.isfinite(measured_m)


class MavlinkVehicle(Simulator):
    """The simulator flown over ``link`` (module docstring). ``planner_free``: no goal or
    progress end conditions (collision and time limit only), for a vehicle flown by a
    ground station or a companion with a mission of its own."""

    def __init__(self, world, config: Config, link: Link, *, lockstep: bool,
                 planner_free: bool = False, link_timeout_s: float = 10.0) -> None:
        conditions = ([Collision(world, config.vehicle.radius_m),
                       TimeLimit(math.ceil(config.sim.time_limit_s / config.sim.physics_dt_s))]
                      if planner_free else standard_conditions(world, config))
        super().__init__(world, None, config, conditions=conditions,  # type: ignore[arg-type]
                         autopilot=WireAutopilot(link, config))  # type: ignore[arg-type]
        self.link, self.lockstep, self.link_timeout_s = link, lockstep, link_timeout_s
        self.counts: Counter[str] = Counter()
        self.setpoint: wire.Setpoint | None = None
        self.setpoint_t = -math.inf
        self.heartbeat_every = max(1, round(1.0 / config.sim.physics_dt_s))
        self.wall_start = 0.0

    def wait_for_companion(self, timeout_s: float) -> None:
        """Wait (wall clock) for a companion's ``HEARTBEAT``; raise ``LinkLost``."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.link.recv(0.1)
            if msg is not None and msg.get_type() == "HEARTBEAT" \
                    and msg.type == mavlink.MAV_TYPE_ONBOARD_CONTROLLER:
                return
        raise LinkLost(f"no companion HEARTBEAT on {self.link.describe} in {timeout_s:g} s")

    def reset(self, rng: np.random.Generator, start: Pose | None = None, goal=None) -> None:
        self._heartbeat(mavlink.MAV_STATE_ACTIVE)
        super().reset(rng, start, goal)
        self.setpoint, self.setpoint_t = None, -math.inf
        self.wall_start = time.monotonic()

    def _heartbeat(self, status: int) -> None:
        self.link.send(self.link.mav.heartbeat_encode(
            mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_GENERIC,
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED | mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED, 0, status))

    def _control(self, t: float) -> None:
        """Exchange of the tick (module docstring), then the command flown this tick."""
        if self.tick % self.heartbeat_every == 0:
            self._heartbeat(mavlink.MAV_STATE_ACTIVE)
        stamp = wire.ns(t)
        self.link.send(self.link.mav.timesync_encode(0, stamp))
        if self.lockstep:
            self._wait_answer(stamp)
        else:
            self._drain()
            lag = self.wall_start + t - time.monotonic()
            if lag > 0:
                time.sleep(lag)
        if self.setpoint is None or t - self.setpoint_t > SETPOINT_TIMEOUT_S:
            if self.setpoint is not None:
                self.counts["setpoint_timeouts"] += 1
                self.setpoint = None
            self.command = Command(self.state.yaw, 0.0)
        else:
            self.command = self.setpoint.command(self.state.yaw, self.config.sim.physics_dt_s)

    def _wait_answer(self, stamp: int) -> None:
        deadline = time.monotonic() + self.link_timeout_s
        while True:
            msg = self.link.recv(max(deadline - time.monotonic(), 0.0))
            if msg is None:
                raise LinkLost(f"no TIMESYNC answer from the companion for "
                               f"{self.link_timeout_s:g} s (lockstep)")
            if self._handle(msg) == stamp:
                return

    def _drain(self) -> None:
        while (msg := self.link.recv(0.0)) is not None:
            self._handle(msg)

    def _handle(self, msg) -> int | None:
        """Handle one received message; the ``ts1`` of a TIMESYNC answer, else None."""
        kind = msg.get_type()
        if kind == "SET_POSITION_TARGET_LOCAL_NED":
            if msg.target_system not in (0, VEHICLE_ID[0]):
                self.counts["foreign"] += 1
                return None
            setpoint = wire.read_setpoint(msg)
            if setpoint is None:
                self.counts["refused_setpoints"] += 1
                return None
            self.counts["setpoints"] += 1
            self.setpoint, self.setpoint_t = setpoint, self.t_s
        elif kind == "TIMESYNC":
            if msg.tc1 != 0:
                return int(msg.ts1)
            self.link.send(self.link.mav.timesync_encode(time.monotonic_ns(), msg.ts1))
        elif kind == "COMMAND_LONG":
            self._command_long(msg)
        elif kind == "HEARTBEAT":
            self.counts["heartbeats"] += 1
        else:
            self.counts["other"] += 1
        return None

    def _command_long(self, msg) -> None:
        known = (mavlink.MAV_CMD_COMPONENT_ARM_DISARM, mavlink.MAV_CMD_DO_SET_MODE)
        result = (mavlink.MAV_RESULT_ACCEPTED if msg.command in known
                  else mavlink.MAV_RESULT_UNSUPPORTED)
        self.counts["commands"] += 1
        self.link.send(self.link.mav.command_ack_encode(msg.command, result))

    def _pose_error(self, estimate: VehicleState) -> None:
        """The estimate is the companion's: not known here."""

    def _finish(self) -> None:
        super()._finish()
        self.link.send(self.link.mav.statustext_encode(
            mavlink.MAV_SEVERITY_NOTICE, f"sonarnav sim: flight ended: {self.outcome}"
            .encode()))
        self._heartbeat(ENDED)

    def fly(self, rng: np.random.Generator, start: Pose | None = None, goal=None):
        """Reset, then step to the end; the ``Episode``."""
        self.reset(rng, start, goal)
        while self.step() is None:
            pass
        return self.episode()
