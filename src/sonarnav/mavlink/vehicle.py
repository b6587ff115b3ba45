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
request (and decided, if a decision was due, sending its setpoint first).

Real time (no lockstep): a tick starts when the wall clock reaches it, the vehicle
handling setpoints as they arrive while it waits; its odometry goes out at
``pose_rate_hz`` (50 Hz by default: PX4's onboard mode streams ATTITUDE at 100 Hz,
LOCAL_POSITION_NED and ODOMETRY at 30 Hz), the newest fix or the mean of the motion
sensors over its ticks, and never before the clock reaches its stamp; ``TIMESYNC`` at
10 Hz (PX4's rate), answered but never waited for. ``realtime_summary`` gives the
message rates, the setpoint latency and the ``TIMESYNC`` round trip. ``warm_up`` loads
the compiled kernels before the link goes live (a first run compiles them for tens of
seconds, and a vehicle that stalls that long mid-flight loses its companion).
"""

from __future__ import annotations

import math
import time
from collections import Counter

import numpy as np

from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.mavlink import wire
from sonarnav.mavlink.link import COMPANION_ID, VEHICLE_ID, Link, mavlink
from sonarnav.planning import make_planner
from sonarnav.sim.conditions import Collision, TimeLimit, standard_conditions
from sonarnav.sim.simulator import Simulator, run_episode
from sonarnav.types import Belief, Command, OdometrySample, VehicleState

SETPOINT_TIMEOUT_S = 0.5
POSE_RATE_HZ = 50.0     # real time: ATTITUDE + LOCAL_POSITION_NED or ODOMETRY
TIMESYNC_HZ = 10.0      # real time: PX4's rate in its onboard mode
ENDED = mavlink.MAV_STATE_POWEROFF
ENDED_REPEATS = 3     # the final heartbeat, sent this many times


class LinkLost(RuntimeError):
    """No answer from the companion within the link timeout."""


class WireAutopilot:
    """The on-board stack as the vehicle sees it: a MAVLink link. It is handed what the
    ``Simulator`` hands an ``Autopilot`` and sends it; it believes nothing itself."""

    monitor = None
    alternate = False

    def __init__(self, link: Link, config: Config, pose_every: int = 1,
                 hold: bool = False) -> None:
        self.link, self.config = link, config
        self.start = VehicleState(0.0, 0.0, 0.0)
        self.pose_every, self.hold = pose_every, hold
        self.held: list[OdometrySample] = []
        self.outbox: list = []

    def reset(self, rng, start: VehicleState, goal, grid, estimator_rng) -> None:
        """Take-off: the known start pose, once, at time 0."""
        self.start, self.held, self.outbox = start, [], []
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
        """Every ``pose_every`` ticks, the odometry since the last message: the newest
        fix, or the motion sensors' mean over the ticks. Sent now, or with ``hold`` (real
        time) kept in ``outbox`` until the vehicle's clock reaches its stamp."""
        self.held.append(sample)
        if len(self.held) < self.pose_every:
            return
        held, self.held = self.held, []
        mav = self.link.mav
        if sample.fix is not None:
            messages = wire.pose_messages(mav, sample.t_s, sample.fix)
        else:
            if len(held) > 1:
                n = len(held)
                sample = OdometrySample(sample.t_s, sum(h.dt_s for h in held),
                                        sum(h.forward_mps for h in held) / n,
                                        sum(h.left_mps for h in held) / n,
                                        sum(h.yaw_rate for h in held) / n)
            messages = [wire.odometry_message(mav, sample)]
        if not self.hold:
            for msg in messages:
                self.link.send(msg)
        else:
            self.outbox.extend(messages)

    def send_held(self) -> None:
        """Send what ``on_odometry`` held back."""
        for msg in self.outbox:
            self.link.send(msg)
        self.outbox = []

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
                 planner_free: bool = False, link_timeout_s: float = 10.0,
                 pose_rate_hz: float = POSE_RATE_HZ) -> None:
        dt = config.sim.physics_dt_s
        conditions = ([Collision(world, config.vehicle.radius_m),
                       TimeLimit(math.ceil(config.sim.time_limit_s / dt))]
                      if planner_free else standard_conditions(world, config))
        # lockstep: every tick's odometry, as the simulator's own step; real time: the
        # rates of an autopilot's stream
        pose_every = 1 if lockstep else max(1, round(1.0 / (pose_rate_hz * dt)))
        self.wire = WireAutopilot(link, config, pose_every, hold=not lockstep)
        super().__init__(world, None, config, conditions=conditions,  # type: ignore[arg-type]
                         autopilot=self.wire)  # type: ignore[arg-type]
        self.link, self.lockstep, self.link_timeout_s = link, lockstep, link_timeout_s
        self.counts: Counter[str] = Counter()
        self.setpoint: wire.Setpoint | None = None
        self.setpoint_t = -math.inf
        self.heartbeat_every = max(1, round(1.0 / dt))
        self.timesync_every = 1 if lockstep else max(1, round(1.0 / (TIMESYNC_HZ * dt)))
        self.round_trips: list[float] = []
        self.wall_start = self.wall_end = 0.0
        self.latencies: list[float] = []

    def warm_up(self) -> float:
        """Load the compiled kernels now (or compile them, the first run after an
        install), before the link goes live, so that no tick of a flight waits for them:
        half a second of a plain flight in this world. The seconds it took."""
        begin = time.monotonic()
        config = self.config.with_overrides(["sim.time_limit_s=0.5"])
        run_episode(self.world, make_planner("vfh", config), config,
                    np.random.default_rng(0), record=False)
        return time.monotonic() - begin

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
        self.latencies, self.round_trips = [], []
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
        if self.tick % self.timesync_every == 0:
            self.link.send(self.link.mav.timesync_encode(0, stamp))
        if self.lockstep:
            self._wait_answer(stamp)
        else:
            self._drain()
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

    def step(self) -> str | None:
        """One physics tick; in real time, not before the wall clock reaches it."""
        if not self.lockstep and self._started and self.outcome is None:
            self._pace(self.wall_start + self.t_s)
            self.wire.send_held()
        return super().step()

    def _pace(self, until: float) -> None:
        """Handle messages as they come until the wall clock reads ``until``."""
        while (left := until - time.monotonic()) > 0:
            msg = self.link.recv(left)
            if msg is not None:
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
            if not self.lockstep:   # wall clock since the vehicle time it was decided at
                self.latencies.append(time.monotonic() - self.wall_start
                                      - msg.time_boot_ms / 1000.0)
        elif kind == "TIMESYNC":
            if msg.tc1 != 0:
                if (msg.get_srcSystem(), msg.get_srcComponent()) != COMPANION_ID:
                    self.counts["foreign_timesync"] += 1    # a ground station's, say:
                    return None                             # never the end of a tick
                if not self.lockstep:   # ts1: the vehicle time of the request
                    self.round_trips.append(time.monotonic() - self.wall_start
                                            - msg.ts1 / 1e9)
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
        self.wall_end = time.monotonic()
        super()._finish()
        self.link.send(self.link.mav.statustext_encode(
            mavlink.MAV_SEVERITY_NOTICE, f"sonarnav sim: flight ended: {self.outcome}"
            .encode()))
        for _ in range(ENDED_REPEATS):   # on a lossy link one may not arrive
            self._heartbeat(ENDED)

    def realtime_summary(self) -> dict:
        """Of a real-time flight: wall time, message rates both ways, and the setpoint
        latency (ms) — the wall time from the vehicle time a setpoint was decided at
        (``time_boot_ms``: the newest sensor data the companion had) to its arrival."""
        wall = max(self.wall_end - self.wall_start, 1e-9)

        def spread(values: list[float]) -> dict:
            ms = np.array(values) * 1000.0 if values else np.full(1, np.nan)
            return {"median": round(float(np.median(ms)), 2),
                    "p99": round(float(np.percentile(ms, 99)), 2),
                    "max": round(float(np.max(ms)), 2)}

        return {"wall_s": round(wall, 3), "sent_hz": round(self.link.sent / wall, 1),
                "received_hz": round(self.link.received / wall, 1),
                "setpoints_hz": round(self.counts["setpoints"] / wall, 2),
                "setpoint_latency_ms": spread(self.latencies),
                "timesync_rtt_ms": spread(self.round_trips)}

    def fly(self, rng: np.random.Generator, start: Pose | None = None, goal=None):
        """Reset, then step to the end; the ``Episode``."""
        self.reset(rng, start, goal)
        while self.step() is None:
            pass
        return self.episode()
