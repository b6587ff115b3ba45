"""The companion runtime (``sonarnav companion``): the on-board stack the simulator
drives (``onboard.Autopilot``), fed from a MAVLink link instead.

It waits for the vehicle's ``HEARTBEAT``, resets the stack on the take-off pose
(``ATTITUDE`` + ``LOCAL_POSITION_NED``), then per message: odometry (the positioning
system's pose with ``localization.method = truth``, else ``ODOMETRY``'s body velocity and
yaw rate) → ``on_odometry``; ``DISTANCE_SENSOR`` of the forward and panning sonars →
``on_measurements`` (all of one time together), of the downward one → ``on_altitude``.
The forward and panning sonars can come over serial instead (``serial_sonars``,
below).
Every ``sim.planner_period_s`` of the vehicle's time it decides and sends the command as
a ``SET_POSITION_TARGET_LOCAL_NED`` (``wire.setpoint``): 5 Hz with the defaults. With
``lockstep`` a decision falls due at the vehicle's ``TIMESYNC`` request that ends a tick
(answered after it). In real time it reads what has arrived, one message after another
without waiting, and decides as soon as a decision is due and either the link has
nothing more or a message of a later time has come (so a backlog never starves the
decisions); then it waits for the next message. ``warm_up`` loads the compiled kernels
before the link goes live.

It sends its own ``HEARTBEAT`` (``MAV_TYPE_ONBOARD_CONTROLLER``) once a second and
``STATUSTEXT`` when it believes it has reached the goal, when the planner is trapped and
when the watchdog acts. It never arms and never changes mode unless ``arm`` is set.

Safety: a geofence keeps the believed disc of the vehicle inside the map area
(``bounds`` shrunk by the vehicle radius and ``fence_margin_m``): a command is slowed to
the speed that stops at the fence along its heading and along the nose
(``planning.motion.stopping_speed`` over one planner period), to a stop when the vehicle
is already faster than that, and, beyond the fence, to a hover unless it leads back in
(``STATUSTEXT`` the first time; ``fenced`` counts the setpoints slowed). The watchdog
hovers (a zero-velocity setpoint at the believed yaw) while the pose or the sonar data
is older than ``max_age_s`` of the vehicle's time; a link silent
for ``link_timeout_s`` (wall clock) stops the streaming — the autopilot's offboard-loss
fail-safe takes over — and ends the run. Messages from another system, unexpected
ones, malformed bytes and messages older than what was already handled are ignored and
counted (``counts``).

It never holds the world: it knows the map's area (``bounds``), the goal and its
configuration, and hears only what crosses the wire.

Serial sonars (``serial_sonars``, real time only): a sonar's readings can come from
its own serial output (``mavlink.ez4``: an ``EZ4Reader``, or anything whose ``poll()``
returns ``EZ4Reading``s), read without waiting each time round the loop; its
``DISTANCE_SENSOR``s, if the vehicle sends any, are then ignored and counted
(``replaced_by_serial``). The panning sonar's beam angle is not in the EZ4's serial
output: read over serial, its servo is the companion's to sweep (``pan_servo``,
``mavlink.pan``): a servo command every sonar period along the simulated servo's
sweep, and each reading given the angle commanded the servo's lag before it (a reading
with none is dropped and counted, ``pan_angle_unknown``). A reading is stamped with the vehicle's
time: that of the newest message handled plus the wall-clock time (``time.monotonic``)
from its handling to the reading (early by the link's latency, a few ms), never earlier
than the sonar's previous reading; its range is ``ez4.stack_range``'s. Readings before
the take-off are dropped and counted (``serial_before_takeoff``). The watchdog hovers,
too, while a serial sonar's newest reading is older than ``max_age_s``.
"""

from __future__ import annotations

import copy
import math
import time
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.mavlink import ez4, wire
from sonarnav.mavlink.link import VEHICLE_ID, Link, mavlink
from sonarnav.mavlink.pan import PanServo, PanSweep
from sonarnav.onboard.autopilot import Autopilot
from sonarnav.planning.base import Planner, map_config
from sonarnav.planning.motion import stopping_speed
from sonarnav.recording.base import DecisionRecord
from sonarnav.recording.mcap_recorder import McapRecorder
from sonarnav.sensing.faults import FaultySonarArray, sonar_array
from sonarnav.types import Command, Measurement, OdometrySample, VehicleState

HEARTBEAT_S = 1.0


@dataclass(frozen=True)
class MapArea:
    """The area (m) the mission is flown in: what the certainty grid covers (with its
    margin), as ``CertaintyGrid.for_world`` reads a world's ``bounds``."""

    bounds: tuple[float, float, float, float]


def geofence(bounds, inset_m: float) -> tuple[float, float, float, float]:
    """``bounds`` (x0, y0, x1, y1, m) shrunk by ``inset_m`` on every side: where the
    centre of the vehicle may be; ``ValueError`` when nothing is left."""
    x0, y0, x1, y1 = (float(b) for b in bounds)
    fence = (x0 + inset_m, y0 + inset_m, x1 - inset_m, y1 - inset_m)
    if not (fence[0] < fence[2] and fence[1] < fence[3]):
        raise ValueError(f"no room inside the geofence of {tuple(bounds)} "
                         f"(inset {inset_m:g} m)")
    return fence


def onboard_streams(seed: int, config: Config) -> tuple[np.random.Generator,
                                                       np.random.Generator]:
    """The planner's and the estimator's generators of the flight of ``seed``, spawned
    in the order the simulator spawns them (planner, faults, estimator, odometry)."""
    rng = np.random.default_rng(seed)
    planner_rng = rng.spawn(1)[0]
    if isinstance(sonar_array(config), FaultySonarArray):
        rng.spawn(1)
    estimator_rng, _ = rng.spawn(2)
    return planner_rng, estimator_rng


class SonarSource(Protocol):
    """A sonar read by the companion itself: ``poll()``, without waiting, returns the
    readings that have come since the last call, stamped on ``time.monotonic``'s clock
    (``ez4.EZ4Reader``)."""

    def poll(self) -> list[ez4.EZ4Reading]: ...


class Companion:
    """The companion on ``link`` (module docstring); ``say`` gets its one-line notices;
    ``serial_sonars`` maps a sonar's name (``ez4.SERIAL_SONARS``: "forward", "pan") to
    the source its readings come from instead of MAVLink; a serial "pan" needs
    ``pan_servo``, the servo the companion sweeps it with."""

    def __init__(self, link: Link, planner: Planner, config: Config, goal, bounds, *,
                 seed: int = 0, lockstep: bool = False, arm: bool = False,
                 max_age_s: float = 0.5, link_timeout_s: float = 3.0,
                 fence_margin_m: float = 0.0,
                 serial_sonars: Mapping[str, SonarSource] | None = None,
                 pan_servo: PanServo | None = None,
                 recorder: McapRecorder | None = None,
                 say: Callable[[str], None] = lambda line: None) -> None:
        self.serial_sonars = dict(serial_sonars or {})
        self.recorder = recorder
        unknown = sorted(set(self.serial_sonars) - set(ez4.SERIAL_SONARS))
        if unknown:
            raise ValueError(f"serial sonars can only be {', '.join(ez4.SERIAL_SONARS)}, "
                             f"not {', '.join(unknown)}")
        if self.serial_sonars and lockstep:
            raise ValueError("serial sonars read in real time: not with lockstep")
        if ("pan" in self.serial_sonars) != (pan_servo is not None):
            raise ValueError("a panning sonar over serial needs the servo that pans it "
                             "(pan_servo), and a pan servo a panning sonar over serial")
        self.pan_servo = pan_servo
        self.pan: PanSweep | None = None   # the sweep of the flight, from the take-off
        self.pan_commands = 0              # servo commands sent
        self.link, self.config, self.say = link, config, say
        self.autopilot = Autopilot(planner, config)
        self.goal = (float(goal[0]), float(goal[1]))
        self.area = MapArea(tuple(float(b) for b in bounds))  # type: ignore[arg-type]
        self.grid_config = map_config(planner, config)
        if not fence_margin_m >= 0:
            raise ValueError(f"the fence margin must be >= 0 m, got {fence_margin_m!r}")
        self.fence = geofence(self.area.bounds, config.vehicle.radius_m + fence_margin_m)
        self.seed, self.lockstep, self.arm = seed, lockstep, arm
        self.max_age_s, self.link_timeout_s = max_age_s, link_timeout_s
        self.truth = config.localization.method == "truth"
        self.period_ns = wire.ns(config.sim.planner_period_s)
        self.counts: Counter[str] = Counter()
        self.fenced = 0   # setpoints the geofence slowed
        self.states = 0   # states handed to the recorder
        self.connected = self.started = self.ended = False
        self.target = VEHICLE_ID
        self.attitude = None
        self.pending: list[Measurement] = []
        self.pending_ms = -1
        self.last_pose_ms = self.last_sonar_ms = self.now_ms = -1
        self.last_odometry_us = 0
        self.last_serial_ms = {name: -1 for name in self.serial_sonars}
        self.now_wall = 0.0         # time.monotonic() when now_ms was last advanced
        self.next_ns = 0
        self.decisions = self.setpoints = 0
        self.told: set[str] = set()
        self.stale = False
        self.wall_takeoff = self.wall_end = 0.0

    # ------------------------------------------------------------------ the loop
    def run(self, connect_timeout_s: float = 30.0) -> int:
        """Serve the link until the vehicle ends the flight (0) or goes silent (1)."""
        started = last_heard = time.monotonic()
        last_beat = -HEARTBEAT_S
        while not self.ended:
            now = time.monotonic()
            if now - last_beat >= HEARTBEAT_S:
                self.heartbeat()
                last_beat = now
            self.poll_sonars()
            if self.lockstep or not self.started:
                msg = self.link.recv(0.05)
                if msg is not None:
                    if self.handle(msg):
                        last_heard = time.monotonic()
                    continue
            else:   # real time: what has come, then the decision if due, then wait
                while (msg := self.link.recv(0.0)) is not None:
                    if self.handle(msg):
                        last_heard = time.monotonic()
                    if self.now_ms * 1_000_000 > self.next_ns:
                        break       # a later tick has begun: decide on what came first
                self.decide_if_due()
                if msg is not None:
                    continue
                msg = self.link.recv(0.01)
                if msg is not None:
                    if self.handle(msg):
                        last_heard = time.monotonic()
                    continue
            silent = time.monotonic() - (last_heard if self.connected else started)
            limit = self.link_timeout_s if self.connected else connect_timeout_s
            if silent > limit:
                what = "lost the link" if self.connected else "heard no vehicle"
                self.say(f"{what}: nothing from the vehicle for {silent:.1f} s; stopped "
                         "streaming setpoints (the autopilot's offboard-loss fail-safe "
                         "takes over)")
                return 1
        return 0

    def warm_up(self) -> float:
        """Load the compiled kernels now (or compile them: the first run after an
        install), before the link goes live, so that no flight waits for them: half a
        second of a throwaway copy of the stack, on made-up data through the wire's own
        encoding. The seconds it took."""
        begin = time.monotonic()
        mav, parser = mavlink.MAVLink(None), mavlink.MAVLink(None)

        def through(msg):
            return parser.parse_buffer(msg.pack(mav))[0]

        x0, y0, x1, y1 = self.area.bounds
        start = wire.state_of(*(through(m) for m in wire.pose_messages(
            mav, 0.0, VehicleState((x0 + x1) / 2, (y0 + y1) / 2, 0.0, 0.0, 1.0))))
        autopilot = Autopilot(copy.deepcopy(self.autopilot.planner), self.config)
        planner_rng, estimator_rng = onboard_streams(0, self.config)
        autopilot.reset(planner_rng, start, self.goal,
                        CertaintyGrid.for_world(self.area, self.config, self.grid_config),
                        estimator_rng)
        sonar = self.config.sonar
        for tick in range(1, 6):
            t = tick / 10.0
            readings = [wire.measurement(through(wire.distance_sensor(
                mav, t, name, bearing, 2.0, sonar)), sonar)
                for name, bearing in (("forward", 0.0), ("pan", 0.3 * tick))]
            autopilot.on_measurements([m for m in readings if m is not None], t)
            down = through(wire.distance_sensor(mav, t, "down", 0.0, 1.0, sonar))
            autopilot.on_altitude(wire.reading_range(down, sonar), t)
            sample = wire.odometry_sample(through(wire.odometry_message(
                mav, OdometrySample(t, 0.1, 0.5, 0.0, 0.1))), round((t - 0.1) * 1e6))
            pose = wire.state_of(*(through(m) for m in wire.pose_messages(mav, t, start)))
            autopilot.on_odometry(sample if not self.truth else OdometrySample(
                t, 0.1, pose.speed, 0.0, pose.yaw_rate, fix=pose))
            autopilot.decide(t)
        through(wire.setpoint(mav, 0.5, self.target, Command(0.0, 0.5), 0.0))
        return time.monotonic() - begin

    def heartbeat(self) -> None:
        self.link.send(self.link.mav.heartbeat_encode(
            mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
            mavlink.MAV_STATE_ACTIVE))

    def poll(self) -> None:
        """Handle everything the link holds now (the in-process reference's turn)."""
        while not self.ended and (msg := self.link.recv(0.0)) is not None:
            self.handle(msg)

    # ------------------------------------------------------------------ messages
    def handle(self, msg) -> bool:
        """Handle one message; True if it came from the vehicle."""
        if msg.get_srcSystem() != self.target[0] or \
                msg.get_srcComponent() != self.target[1]:
            self.counts["foreign"] += 1
            return False
        kind = msg.get_type()
        handler = getattr(self, f"_on_{kind.lower()}", None)
        if handler is None or (not self.started and kind not in ("HEARTBEAT", "ATTITUDE",
                                                                 "LOCAL_POSITION_NED")):
            self.counts["ignored"] += 1
        else:
            before = self.now_ms
            handler(msg)
            if self.now_ms != before:
                self.now_wall = time.monotonic()
        return True

    def _on_heartbeat(self, msg) -> None:
        if not self.connected:
            self.connected = True
            self.say(f"vehicle {msg.get_srcSystem()}/{msg.get_srcComponent()} on "
                     f"{self.link.describe}")
            if self.arm:
                self._send_arm()
        if msg.system_status == mavlink.MAV_STATE_POWEROFF:
            self.ended = True
            self.wall_end = time.monotonic()

    def _send_arm(self) -> None:
        self.link.send(self.link.mav.command_long_encode(
            self.target[0], self.target[1], mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0,
            1, 0, 0, 0, 0, 0, 0))

    def _on_attitude(self, msg) -> None:
        self.attitude = msg

    def _on_local_position_ned(self, msg) -> None:
        att = self.attitude
        if att is None or att.time_boot_ms != msg.time_boot_ms:
            self.counts["unpaired"] += 1
            return
        if not self.started:
            self._take_off(wire.state_of(att, msg))
            return
        if msg.time_boot_ms <= self.last_pose_ms:
            self.counts["out_of_order"] += 1
            return
        if not self.truth:
            self.counts["ignored"] += 1     # the estimator's own pose rules
            return
        fix = wire.state_of(att, msg)
        dt = (msg.time_boot_ms - self.last_pose_ms) / 1000.0
        self._odometry(msg.time_boot_ms, OdometrySample(
            msg.time_boot_ms / 1000.0, dt, fix.speed, 0.0, fix.yaw_rate, fix=fix))

    def _on_odometry(self, msg) -> None:
        if self.truth:
            self.counts["ignored"] += 1
            return
        if msg.time_usec <= self.last_odometry_us:
            self.counts["out_of_order"] += 1
            return
        sample = wire.odometry_sample(msg, self.last_odometry_us)
        self.last_odometry_us = int(msg.time_usec)
        self._odometry(msg.time_usec // 1000, sample)

    def _odometry(self, t_ms: int, sample: OdometrySample) -> None:
        self._flush()
        self.autopilot.on_odometry(sample)
        self.last_pose_ms = max(self.last_pose_ms, t_ms)
        self.now_ms = max(self.now_ms, t_ms)
        self._record_state(sample.t_s)

    def _record_state(self, t_s: float) -> None:
        if self.recorder is not None:
            assert self.autopilot.grid is not None
            self.recorder.on_tick(self.states, t_s, None, self.autopilot.belief,
                                  self.autopilot.grid)
            self.states += 1

    def _take_off(self, start: VehicleState) -> None:
        planner_rng, estimator_rng = onboard_streams(self.seed, self.config)
        grid = CertaintyGrid.for_world(self.area, self.config, self.grid_config)
        self.autopilot.reset(planner_rng, start, self.goal, grid, estimator_rng)
        self.started = True
        self.wall_takeoff = time.monotonic()
        self.last_pose_ms = self.last_sonar_ms = self.now_ms = 0
        self.last_serial_ms = {name: 0 for name in self.serial_sonars}
        if self.pan_servo is not None:
            self.pan = PanSweep(self.pan_servo, self.config.sonar)
        self._record_state(0.0)
        self.say(f"took off at ({start.x:.2f}, {start.y:.2f}) for the goal "
                 f"({self.goal[0]:.2f}, {self.goal[1]:.2f})")

    def _on_distance_sensor(self, msg) -> None:
        t_ms = int(msg.time_boot_ms)
        if t_ms < self.last_sonar_ms:
            self.counts["out_of_order"] += 1
            return
        if wire.SONAR_NAMES.get(int(msg.id)) in self.serial_sonars:
            self.counts["replaced_by_serial"] += 1
            self.now_ms = max(self.now_ms, t_ms)
            return
        if msg.id == wire.SONAR_IDS["down"]:
            self._flush()
            self.autopilot.on_altitude(wire.reading_range(msg, self.config.sonar),
                                       t_ms / 1000.0)
        else:
            m = wire.measurement(msg, self.config.sonar)
            if m is None:
                self.counts["ignored"] += 1
                return
            if t_ms != self.pending_ms:
                self._flush()
            self.pending_ms = t_ms
            self.pending.append(m)
        self.last_sonar_ms = t_ms
        self.now_ms = max(self.now_ms, t_ms)

    def poll_sonars(self) -> None:
        """Sweep the pan servo if a command is due, and hand the stack what the serial
        sonars have sent since the last call (each reading stamped with the vehicle's
        time, a serial pan reading with its angle: module docstring)."""
        if self.pan is not None:
            t_ms = self.now_ms + round((time.monotonic() - self.now_wall) * 1000.0)
            if self.pan.due(t_ms):
                self.link.send(self.pan.servo.message(self.link.mav, self.target,
                                                      self.pan.command(t_ms)))
                self.pan_commands += 1
        for name, source in self.serial_sonars.items():
            for reading in source.poll():
                if not self.started:
                    self.counts["serial_before_takeoff"] += 1
                    continue
                t_ms = max(self.now_ms + round((reading.t_s - self.now_wall) * 1000.0),
                           self.last_serial_ms[name])
                bearing = 0.0
                if name == "pan":
                    assert self.pan is not None
                    angle = self.pan.angle_at(t_ms)
                    if angle is None:
                        self.counts["pan_angle_unknown"] += 1
                        continue
                    bearing = angle
                if t_ms != self.pending_ms:
                    self._flush()
                self.pending_ms = t_ms
                self.pending.append(Measurement(t_ms / 1000.0, name, bearing,
                                                ez4.stack_range(reading.range_m,
                                                                self.config.sonar)))
                self.last_serial_ms[name] = t_ms

    def _flush(self) -> None:
        """The measurements of one time, to the stack together (as the simulator does)."""
        if self.pending:
            readings, _ = self.autopilot.on_measurements(self.pending, self.pending[0].t_s)
            self.pending = []
            if self.recorder is not None:
                for reading in readings:
                    self.recorder.on_reading(reading)

    def _on_timesync(self, msg) -> None:
        if msg.tc1 != 0:
            return                                   # an answer to nobody: ours are none
        self.now_ms = max(self.now_ms, msg.ts1 // 1_000_000)
        if self.lockstep:
            self.decide_if_due(int(msg.ts1))
        self.link.send(self.link.mav.timesync_encode(time.monotonic_ns() or 1, msg.ts1))

    def _on_statustext(self, msg) -> None:
        self.say(f"vehicle says: {msg.text}")

    def _on_command_ack(self, msg) -> None:
        self.counts["command_acks"] += 1

    # ------------------------------------------------------------------ decisions
    def decide_if_due(self, now_ns: int | None = None) -> None:
        """Decide if the vehicle's time (ns) has reached the next decision."""
        now = now_ns if now_ns is not None else self.now_ms * 1_000_000
        if not self.started or now < self.next_ns:
            return
        self._decide(now / 1e9)
        while self.next_ns <= now:
            self.next_ns += self.period_ns

    def _decide(self, t_s: float) -> None:
        self._flush()
        state = self.autopilot.state
        newest_sonar = max([self.last_sonar_ms, *self.last_serial_ms.values()])
        stale = [what for what, last in (("pose", self.last_pose_ms),
                                         ("sonar", newest_sonar),
                                         *((f"serial {name} sonar", ms)
                                           for name, ms in self.last_serial_ms.items()))
                 if t_s - last / 1000.0 > self.max_age_s]
        if stale:
            command = Command(state.yaw, 0.0)
            if not self.stale:
                self._tell(f"watchdog: stale {' and '.join(stale)} data, hovering",
                           mavlink.MAV_SEVERITY_WARNING, once=False)
            self.stale = True
        else:
            self.stale = False
            decided = self.autopilot.decide(t_s)
            command = decided.command
            if self.recorder is not None:
                self.recorder.on_decision(DecisionRecord(
                    t_s, decided.state.pose, decided.decision, decided.compute_s))
            command = self.fenced_command(state, command)
            self.decisions += 1
            if decided.decision.trapped:
                self._tell("trapped", mavlink.MAV_SEVERITY_WARNING)
            if self._at_goal(state):
                self._tell("goal reached", mavlink.MAV_SEVERITY_INFO)
        self.link.send(wire.setpoint(self.link.mav, t_s, self.target, command, state.yaw))
        self.setpoints += 1

    def fenced_command(self, state: VehicleState, command: Command) -> Command:
        """``command`` under the geofence (module docstring): the vehicle flies along its
        nose while it turns to the commanded heading, so both lines must stop at the
        fence; already faster than that, it brakes to a stop."""
        limit = min(self.fence_speed(state, command.heading),
                    self.fence_speed(state, state.yaw))
        if command.speed <= limit:
            return command
        self.fenced += 1
        self._tell("geofence: held at the edge of the map area", mavlink.MAV_SEVERITY_WARNING)
        return Command(command.heading, limit if state.speed <= limit else 0.0)

    def fence_speed(self, state: VehicleState, heading: float) -> float:
        """The highest speed (m/s) along ``heading`` (rad) from the believed ``state``
        that stops inside the fence (module docstring): inf when the heading never meets
        it, 0 when it leads farther out of a fence the vehicle is already beyond, so a
        vehicle pushed outside may still fly back in."""
        x0, y0, x1, y1 = self.fence
        c, s = detmath.cos(heading), detmath.sin(heading)
        reach = math.inf
        for along, low, high, at in ((c, x0, x1, state.x), (s, y0, y1, state.y)):
            if along > 0:
                reach = min(reach, (high - at) / along)   # < 0 beyond the fence: 0
            elif along < 0:
                reach = min(reach, (low - at) / along)
        return stopping_speed(reach, self.config.vehicle.max_accel_mps2,
                              self.config.sim.planner_period_s)

    def _tell(self, text: str, severity: int, once: bool = True) -> None:
        if once and text in self.told:
            return
        self.told.add(text)
        self.say(text)
        self.link.send(self.link.mav.statustext_encode(
            severity, f"sonarnav: {text}".encode()[:50]))

    @property
    def outcome(self) -> str:
        """How the flight ended as the companion knows it: ``reached`` when it believed
        the vehicle at the goal (at a decision, or now, within ``sim.goal_tolerance_m``),
        else ``ended`` when the vehicle ended the flight, ``link-lost`` otherwise (the
        truth is the vehicle's)."""
        if "goal reached" in self.told or (self.started and self._at_goal(
                self.autopilot.state)):
            return "reached"
        return "ended" if self.ended else "link-lost"

    def _at_goal(self, state: VehicleState) -> bool:
        return detmath.hypot(state.x - self.goal[0], state.y - self.goal[1]) \
            <= self.config.sim.goal_tolerance_m

    def summary(self) -> dict:
        """What the run did and what it ignored; with serial sonars, their counters
        (``ez4.EZ4Reader.counts``) under ``serial_sonars``."""
        wall = max((self.wall_end or time.monotonic()) - self.wall_takeoff, 1e-9)
        summary: dict[str, Any] = {
            "decisions": self.decisions, "setpoints": self.setpoints,
            "wall_s": round(wall, 3) if self.started else None,
            "received_hz": round(self.link.received / wall, 1) if self.started else None,
            "statustext": sorted(self.told), "received": self.link.received,
            "signed": self.link.signed, "fenced": self.fenced,
            "ignored": {"bad_data": self.link.bad_data, "refused": self.link.refused,
                        **dict(sorted(self.counts.items()))}}
        if self.serial_sonars:
            summary["serial_sonars"] = {name: dict(getattr(source, "counts", {}))
                                        for name, source in self.serial_sonars.items()}
        if self.pan_servo is not None:
            summary["pan_commands"] = self.pan_commands
        return summary
