"""MAVLink: what crosses the wire (``mavlink.wire``), the simulated vehicle and the
companion, and the proof — a lockstep flight over UDP loopback between two processes is
exactly the in-process reference flight (``mavlink.reference``: the same messages
through the same pymavlink encoding, in one process)."""

import json
import math
import os
import signal
import socket
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("pymavlink")

from sonarnav import Config, load_world
from sonarnav.config import SonarConfig
from sonarnav.mavlink import wire
from sonarnav.mavlink.companion import Companion
from sonarnav.mavlink.link import COMPANION_ID, VEHICLE_ID, mavlink, memory_pair
from sonarnav.mavlink.reference import fly_over_memory
from sonarnav.mavlink.vehicle import MavlinkVehicle
from sonarnav.planning import make_planner
from sonarnav.planning.checker import _truth_forbidden
from sonarnav.recording.mcap_recorder import McapRecorder, read_recording, recording_metadata
from sonarnav.sim.simulator import Simulator
from sonarnav.types import Command, VehicleState
from sonarnav.world import World

MAV = mavlink.MAVLink(None)


def through_the_wire(msg):
    """``msg`` packed and parsed again, as the other end receives it."""
    parser = mavlink.MAVLink(None)
    return parser.parse_buffer(msg.pack(MAV))[0]


# ------------------------------------------------------------------------ the wire

def test_every_sonar_range_survives_the_centimetres_to_the_bit():
    config = SonarConfig()
    q = config.quantum_m
    ranges = [min(max(n * q, config.min_range_m), config.max_range_m)
              for n in range(0, 260)] + [math.nan]
    for r in ranges:
        msg = through_the_wire(wire.distance_sensor(MAV, 1.25, "pan", 0.3, r, config))
        m = wire.measurement(msg, config)
        assert m.sonar == "pan" and m.t_s == 1.25
        assert m.range_m == r or (math.isnan(r) and math.isnan(m.range_m))
        assert m.bearing == pytest.approx(0.3, abs=1e-7)        # a float32 quaternion


def test_forward_and_down_sonars_are_told_apart_by_id_and_orientation():
    config = SonarConfig()
    forward = through_the_wire(wire.distance_sensor(MAV, 0.0, "forward", 0.0, 2.54, config))
    down = through_the_wire(wire.distance_sensor(MAV, 0.0, "down", 0.0, 1.016, config))
    assert (forward.id, forward.orientation) == (0, mavlink.MAV_SENSOR_ROTATION_NONE)
    assert (down.id, down.orientation) == (2, mavlink.MAV_SENSOR_ROTATION_PITCH_270)
    assert wire.measurement(forward, config).bearing == 0.0
    assert wire.measurement(down, config) is None
    assert wire.reading_range(down, config) == 1.016


def test_a_pose_crosses_as_float32():
    state = VehicleState(3.25, -1.5, 2.0, 1.2, 1.0, -0.4)
    att, pos = (through_the_wire(m) for m in wire.pose_messages(MAV, 0.5, state))
    back = wire.state_of(att, pos)
    assert (back.x, back.y, back.yaw, back.speed, back.altitude, back.yaw_rate) == \
        pytest.approx((3.25, -1.5, 2.0, 1.2, 1.0, -0.4), abs=1e-6)


def test_a_setpoint_is_the_command_and_a_yaw_rate_setpoint_turns():
    msg = through_the_wire(wire.setpoint(MAV, 0.2, VEHICLE_ID, Command(1.0, 0.8), 0.5))
    sp = wire.read_setpoint(msg)
    assert sp.heading == pytest.approx(1.0, abs=1e-7) and sp.speed == pytest.approx(0.8)
    turn = MAV.set_position_target_local_ned_encode(
        0, 1, 1, 1, wire.IGNORE_POSITION | wire.IGNORE_ACCELERATION | wire.IGNORE_YAW,
        0, 0, 0, 0.0, 0.0, 0, 0, 0, 0, 0.0, -0.5)          # 0.5 rad/s anticlockwise
    command = wire.read_setpoint(through_the_wire(turn)).command(0.25, 0.01)
    assert command == Command(0.25 + 0.5 * 0.01, 0.0)
    body = MAV.set_position_target_local_ned_encode(0, 1, 1, 8, wire.VELOCITY_AND_YAW,
                                                    0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0)
    assert wire.read_setpoint(through_the_wire(body)) is None   # a frame it cannot fly


# ------------------------------------------------------------------------ the vehicle

class Silent:
    """A companion that answers each tick and never sends a setpoint, except ``first``."""

    def __init__(self, link, first=None):
        self.link, self.first = link, first

    def poll(self):
        while (msg := self.link.recv(0.0)) is not None:
            if msg.get_type() == "TIMESYNC" and msg.tc1 == 0:
                if self.first is not None:
                    self.link.send(wire.setpoint(self.link.mav, 0.0, VEHICLE_ID,
                                                 self.first, 0.6682894188305841))
                    self.first = None
                self.link.send(self.link.mav.timesync_encode(1, msg.ts1))


def watch(vehicle, what) -> list:
    """``what(vehicle)`` after each tick's control, as the vehicle flies."""
    seen = []
    original = vehicle._control

    def control(t):
        original(t)
        seen.append(what(vehicle))

    vehicle._control = control
    return seen


@pytest.mark.parametrize("first", [None, Command(0.6682894188305841, 1.0)])
def test_the_vehicle_hovers_half_a_second_after_the_last_setpoint(first):
    config = Config().with_overrides(["sim.time_limit_s=2"])
    world = load_world("fig3-1")
    vehicle_end, other = memory_pair(VEHICLE_ID, COMPANION_ID)
    peer = Silent(other, first)
    vehicle_end.pump = peer.poll
    vehicle = MavlinkVehicle(world, config, vehicle_end, lockstep=True)
    speeds = watch(vehicle, lambda v: v.command.speed)
    episode = vehicle.fly(np.random.default_rng(0))
    assert episode.outcome == "timeout"
    if first is None:
        assert set(speeds) == {0.0} and episode.path_length_m == 0.0
    else:   # flown for 0.5 s after the setpoint of t = 0, hovering from 0.51 s on
        assert all(s > 0.9 for s in speeds[:51]) and set(speeds[51:]) == {0.0}
        assert vehicle.counts["setpoint_timeouts"] == 1 and episode.path_length_m > 0.1


def test_only_the_companion_s_timesync_answer_ends_a_lockstep_tick():
    """A ground station on the link answers each TIMESYNC first: were its answer taken,
    the vehicle would move before the companion's setpoint of the same tick arrived."""
    config = Config().with_overrides(["sim.time_limit_s=0.3"])
    vehicle_end, other = memory_pair(VEHICLE_ID, COMPANION_ID)
    ground_station = mavlink.MAVLink(other, 255, mavlink.MAV_COMP_ID_MISSIONPLANNER)

    class Meddled(Silent):
        def poll(self):
            while (msg := self.link.recv(0.0)) is not None:
                if msg.get_type() == "TIMESYNC" and msg.tc1 == 0:
                    ground_station.send(ground_station.timesync_encode(1, msg.ts1))
                    self.link.send(wire.setpoint(self.link.mav, 0.0, VEHICLE_ID,
                                                 Command(0.0, 1.0), 0.0))
                    self.link.send(self.link.mav.timesync_encode(1, msg.ts1))

    vehicle_end.pump = Meddled(other).poll
    vehicle = MavlinkVehicle(load_world("fig3-1"), config, vehicle_end, lockstep=True)
    speeds = watch(vehicle, lambda v: v.command.speed)
    vehicle.fly(np.random.default_rng(0))
    assert speeds and all(s > 0.9 for s in speeds)        # each tick's setpoint, in time
    assert vehicle.counts["foreign_timesync"] == len(speeds)


# ------------------------------------------------------------------------ the companion

def reachable(root):
    from test_onboard import reachable as follow
    return follow(root)


@pytest.mark.parametrize("method", ["truth", "dead-reckoning"])
def test_the_companion_never_reads_or_holds_the_world(method, monkeypatch, tmp_path):
    """Nothing the companion holds is the world, the simulator or the vehicle's true
    state, its recorder (``--record``) included; it reads none while it handles the
    link."""
    config = Config().with_overrides(["sim.time_limit_s=4", f"localization.method={method}"])
    real = Companion.handle

    def guarded(self, msg):
        with _truth_forbidden():
            return real(self, msg)

    monkeypatch.setattr(Companion, "handle", guarded)
    held = []
    original = Companion._decide

    def spy(self, t_s):
        original(self, t_s)
        held.append(reachable(self))

    monkeypatch.setattr(Companion, "_decide", spy)
    world = load_world("fig3-1")
    recorder = McapRecorder(tmp_path / "f.mcap", None, world.goal, config)
    _, vehicle, companion = fly_over_memory(world, "vfh-star", config, 1, recorder=recorder)
    assert companion.decisions == 20 and held and companion.recorder is recorder
    assert recorder.counts["/planner/command"] == 20
    assert any(o is recorder for o in held[-1])            # the search reached it
    for objects in held[::5]:
        assert not any(isinstance(o, (World, Simulator, MavlinkVehicle)) for o in objects)
        assert all(o is not vehicle.state for o in objects if isinstance(o, VehicleState))
    assert vehicle.counts["commands"] == 0                 # it never armed
    if method != "truth":
        assert companion.autopilot.state.pose != vehicle.state.pose


def test_the_companion_module_imports_neither_the_world_nor_the_simulator():
    code = ("import sys, sonarnav.mavlink.companion as c\n"
            "print(sorted(m for m in sys.modules if m.startswith(('sonarnav.world', "
            "'sonarnav.sim', 'sonarnav.mavlink.vehicle', 'sonarnav.evaluation'))))")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env=env, timeout=120)
    modules = eval(done.stdout.strip().splitlines()[-1])
    # the map's beam loads sonarnav.world's kernels (sensing.kernels uses its
    # bucket_range): the package, never a World (what the companion holds is checked
    # above); nothing of the simulator, the vehicle or the evaluation
    assert not [m for m in modules if not m.startswith("sonarnav.world")]


def test_foreign_and_malformed_messages_are_ignored_and_counted():
    config = Config()
    here, there = memory_pair(COMPANION_ID, VEHICLE_ID)
    companion = Companion(here, make_planner("vfh", config), config, (12, 9),
                          (0, 0, 14, 11))
    stranger = mavlink.MAVLink(there, srcSystem=42, srcComponent=1)   # writes to `here`
    rng = np.random.default_rng(0)
    there.write(bytes(rng.integers(0, 256, 500, dtype=np.uint8)))    # noise on the link
    for msg in wire.pose_messages(stranger, 0.0, VehicleState(1, 1, 0)):
        stranger.send(msg)
    there.mav.send(there.mav.distance_sensor_encode(0, 15, 610, 100, 1, 9, 2, 255))
    companion.poll()
    summary = companion.summary()
    assert not companion.started                 # the stranger's pose was no take-off
    # noise parses as BAD_DATA, or as a frame of an unknown message id from anyone
    ignored = summary["ignored"]
    assert ignored["bad_data"] > 0 and ignored["foreign"] >= 2 and ignored["ignored"] >= 1


def test_the_companion_stops_when_nobody_answers():
    config = Config()
    port = free_port()
    from sonarnav.mavlink.link import connect
    link = connect(f"udpout:127.0.0.1:{port}", COMPANION_ID)
    said = []
    try:
        companion = Companion(link, make_planner("vfh", config), config, (12, 9),
                              (0, 0, 14, 11), say=said.append)
        assert companion.run(connect_timeout_s=0.3) == 1
    finally:
        link.close()
    assert "stopped streaming" in said[-1]


# ------------------------------------------------------------------------ the proof

def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def loopback(world: str, planner: str, seed: int, overrides: list[str], tmp_path,
             key=None, forger=None, companion_args=()):
    """The two commands of the docs over UDP loopback in lockstep (both with ``--key
    key`` if given; ``forger(port)`` started once the vehicle is bound and stopped
    after the flight; ``companion_args`` added to the companion's): the vehicle's JSON,
    the companion's, the companion's stderr."""
    world_obj = load_world(world)
    port = free_port()
    sets = ["--set", *overrides] if overrides else []
    keys = ["--key", str(key)] if key is not None else []
    sim = subprocess.Popen(
        [sys.executable, "-m", "sonarnav", "sim", "--mavlink", f"udpin:127.0.0.1:{port}",
         "--world", world, "--seed", str(seed), "--lockstep", "--json", "--wait", "60",
         *keys, *sets], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, start_new_session=True)
    companion = stop = None
    try:
        assert "vehicle on" in sim.stderr.readline()          # bound: the companion may go
        if forger is not None:
            stop = forger(port)
        companion = subprocess.Popen(
            [sys.executable, "-m", "sonarnav", "companion", "--connect",
             f"udpout:127.0.0.1:{port}", "--planner", planner, "--goal",
             *map(str, world_obj.goal), "--bounds", *map(str, world_obj.bounds),
             "--seed", str(seed), "--lockstep", "--json", *keys, *companion_args, *sets],
            cwd=tmp_path,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            start_new_session=True)
        out, err = sim.communicate(timeout=240)
        c_out, c_err = companion.communicate(timeout=60)
        assert sim.returncode == 0, err
        assert companion.returncode == 0, c_err
        return json.loads(out), json.loads(c_out), c_err
    finally:
        if stop is not None:
            stop()
        for process in (sim, companion):
            if process is not None and process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


FLIGHTS = [
    pytest.param("fig3-1", "vfh-star", 0, [], marks=pytest.mark.slow, id="fig3-1-vfh-star"),
    pytest.param("long-wall", "vfh", 1, ["sim.time_limit_s=12"], id="long-wall-vfh"),
    pytest.param("fig3-1", "bendy-ruler", 3,
                 ["sim.time_limit_s=10", "localization.method=dead-reckoning"],
                 id="fig3-1-bendy-ruler-dead-reckoning"),
    pytest.param("fig3-1", "vfh-star", 1, [], id="fig3-1-vfh-star-seed-1"),
    pytest.param("long-wall", "bendy-ruler", 0,
                 ["sim.time_limit_s=8", "localization.method=particle-filter"],
                 id="long-wall-bendy-ruler-particle-filter"),
    # the courses of Table 5.1 and every scenario, each planner family, 10 s each
    *(pytest.param(course, planner, seed, ["sim.time_limit_s=10"],
                   id=f"{course}-{planner}")
      for course, seed in (("course-a", 2), ("course-b", 3), ("course-c", 4),
                           ("course-d", 5))
      for planner in ("vfh-star", "vfh-star-global")),
    *(pytest.param(world, planner, 6, ["sim.time_limit_s=10"], id=f"{world}-{planner}")
      for world, planner in (("unstructured", "vfh-plus"), ("room", "vfh-star"),
                             ("room", "vff"), ("three-walls", "vfh"),
                             ("close-quarters", "bendy-ruler"),
                             ("perpendicular-wall", "vfh-star-global"),
                             ("barn-12", "vfh-star-global"))),
]


@pytest.mark.parametrize(("world", "planner", "seed", "overrides"), FLIGHTS)
def test_a_lockstep_flight_over_udp_is_the_in_process_reference(world, planner, seed,
                                                                 overrides, tmp_path):
    """The two commands over UDP loopback fly the in-process reference's flight, the
    companion recording it (``--record``: one command per decision), which changes
    nothing."""
    vehicle, companion, said = loopback(world, planner, seed, overrides, tmp_path,
                                        companion_args=["--record", "flight.mcap"])
    config = Config().with_overrides(overrides) if overrides else Config()
    episode, ref_vehicle, ref_companion = fly_over_memory(load_world(world), planner,
                                                          config, seed)
    assert (vehicle["outcome"], vehicle["time_s"], vehicle["path_length_m"]) == (
        episode.outcome, round(episode.time_s, 3), round(episode.path_length_m, 3))
    assert vehicle["min_clearance_m"] == round(episode.min_clearance_m, 3)
    assert vehicle["steps"] == ref_vehicle.counts["setpoints"] == companion["setpoints"]
    assert companion["decisions"] == ref_companion.decisions
    assert companion["ignored"]["bad_data"] == 0 and vehicle["mavlink"]["bad_data"] == 0
    assert said.count("not authenticated") == 1          # no --key: said once
    commands = list(read_recording(tmp_path / "flight.mcap", topics=["/planner/command"]))
    assert len(commands) == companion["decisions"]
    assert recording_metadata(tmp_path / "flight.mcap")["outcome"] in ("reached", "ended")


# ------------------------------------------------------------------------ signing

KEY = bytes(range(7, 39))


def test_signed_links_refuse_unsigned_wrongly_signed_and_replayed_messages():
    vehicle_end, companion_end = memory_pair(VEHICLE_ID, COMPANION_ID)
    vehicle_end.sign(KEY, 0)
    companion_end.sign(KEY, 1)
    setpoint = wire.setpoint(companion_end.mav, 0.0, VEHICLE_ID, Command(1.0, 2.0), 0.0)
    companion_end.send(setpoint)
    assert vehicle_end.recv(0.0).get_type() == "SET_POSITION_TARGET_LOCAL_NED"
    # another program on the link, with the companion's ids: it writes into the vehicle
    forger = mavlink.MAVLink(companion_end, *COMPANION_ID)
    forger.send(wire.setpoint(forger, 0.0, VEHICLE_ID, Command(0.0, 3.0), 0.0))
    forger.send(forger.command_long_encode(*VEHICLE_ID, mavlink.MAV_CMD_COMPONENT_ARM_DISARM,
                                           0, 1, 0, 0, 0, 0, 0, 0))
    forger.signing.secret_key, forger.signing.sign_outgoing = bytes(32), True   # a wrong key
    forger.signing.timestamp = companion_end.mav.signing.timestamp + 1000
    forger.send(wire.setpoint(forger, 0.0, VEHICLE_ID, Command(0.0, 3.0), 0.0))
    companion_end.write(setpoint.get_msgbuf())                # the good one, replayed
    assert vehicle_end.recv(0.0) is None
    assert (vehicle_end.refused, vehicle_end.bad_data, vehicle_end.received) == (4, 0, 1)
    companion_end.send(setpoint)                              # the companion, still heard
    assert vehicle_end.recv(0.0).get_type() == "SET_POSITION_TARGET_LOCAL_NED"


@pytest.mark.parametrize("content", [None, b"", b"sixteen bytes...", bytes(33), "directory"])
@pytest.mark.parametrize("command", ["sim", "companion"])
def test_a_key_file_of_the_wrong_size_or_unreadable_is_one_line_naming_the_option(
        command, content, tmp_path, capsys):
    from sonarnav.cli import main
    path = tmp_path / "key"
    if content == "directory":
        path.mkdir()
    elif content is not None:
        path.write_bytes(content)
    port = free_port()
    argv = (["sim", "--mavlink", f"udpin:127.0.0.1:{port}", "--world", "fig3-1"]
            if command == "sim" else
            ["companion", "--connect", f"udpout:127.0.0.1:{port}", "--goal", "12", "9",
             "--bounds", "0", "0", "14", "11"])
    assert main([*argv, "--key", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sonarnav: error: --key: "), err
    assert str(path) in err


def send_every(port: int, period_s: float, datagrams):
    """From another socket: the datagrams ``datagrams()`` returns, to ``port``, every
    ``period_s`` (s) until the returned ``stop`` is called, which joins the thread and
    returns how many were sent."""
    import threading
    done = threading.Event()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sent = [0]

    def send():
        while not done.wait(period_s):
            for data in datagrams():
                sock.sendto(data, ("127.0.0.1", port))
                sent[0] += 1

    thread = threading.Thread(target=send, daemon=True)
    thread.start()

    def stop() -> int:
        done.set()
        thread.join()
        sock.close()
        return sent[0]

    return stop


def forge(port: int):
    """As the companion (1/191) would: unsigned velocity setpoints and arm commands, and
    a setpoint signed with another key, every 10 ms, to the vehicle's port
    (``send_every``)."""
    mav = mavlink.MAVLink(None, *COMPANION_ID)
    wrong = mavlink.MAVLink(None, *COMPANION_ID)
    wrong.signing.secret_key, wrong.signing.sign_outgoing = bytes(32), True
    wrong.signing.timestamp = 10 ** 12
    messages = [wire.setpoint(mav, 0.0, VEHICLE_ID, Command(0.0, 3.0), 0.0).pack(mav),
                mav.command_long_encode(*VEHICLE_ID, mavlink.MAV_CMD_COMPONENT_ARM_DISARM,
                                        0, 1, 0, 0, 0, 0, 0, 0).pack(mav),
                wire.setpoint(wrong, 0.0, VEHICLE_ID, Command(3.0, 3.0), 0.0).pack(wrong)]
    return send_every(port, 0.01, lambda: messages)


def test_forged_setpoints_and_arm_commands_change_nothing_on_a_signed_link(tmp_path):
    key = tmp_path / "key"
    key.write_bytes(KEY)
    overrides = ["sim.time_limit_s=6"]
    vehicle, companion, said = loopback("fig3-1", "vfh", 0, overrides, tmp_path, key=key,
                                        forger=forge)
    episode, _, ref_companion = fly_over_memory(load_world("fig3-1"), "vfh",
                                                Config().with_overrides(overrides), 0)
    assert (vehicle["outcome"], vehicle["time_s"], vehicle["path_length_m"]) == (
        episode.outcome, round(episode.time_s, 3), round(episode.path_length_m, 3))
    link = vehicle["mavlink"]
    assert link["signed"] and companion["signed"]
    assert link["refused"] > 100 and link["bad_data"] == 0     # 3 forgeries every 10 ms
    assert link.get("commands", 0) == 0                        # no arm command reached it
    assert link["setpoints"] == companion["setpoints"] == ref_companion.setpoints
    assert "not authenticated" not in said
