"""MAVLink faults between the simulated vehicle and the companion, over UDP loopback:
noise on the vehicle's port, the companion killed mid-flight, a link that delays and
loses messages (the flights of ``tests/test_mavlink.py``'s ``loopback``); and the
companion's geofence."""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from contextlib import suppress

import numpy as np
import pytest

pytest.importorskip("pymavlink")

from sonarnav import Config, load_world
from sonarnav.geometry import Pose
from sonarnav.mavlink.companion import Companion
from sonarnav.mavlink.link import COMPANION_ID, VEHICLE_ID, memory_pair
from sonarnav.mavlink.reference import fly_over_memory
from sonarnav.mavlink.vehicle import MavlinkVehicle
from sonarnav.planning import make_planner
from sonarnav.planning.motion import stopping_speed
from sonarnav.types import Command, VehicleState
from sonarnav.world.shapes import ShapeWorld
from test_mavlink import free_port, loopback, send_every, watch


def spray(port: int, seed: int = 0):
    """From another socket: random bytes (1-280 of them, now and then starting with a
    MAVLink 1 or 2 start byte so the parser takes them for a frame) every 5 ms to
    ``port`` (``send_every``), until the returned ``stop`` is called."""
    rng = np.random.default_rng(seed)

    def noise():
        data = bytearray(rng.integers(0, 256, int(rng.integers(1, 281)), dtype=np.uint8))
        if rng.random() < 0.5:
            data[0] = 0xFD if rng.random() < 0.5 else 0xFE
        return [bytes(data)]

    stop = send_every(port, 0.005, noise)

    def stopped():
        assert stop() > 100

    return stopped


def test_random_bytes_at_the_vehicles_port_change_nothing(tmp_path):
    """Noise from a third process while the two fly in lockstep: the flight is the
    in-process reference, bit for bit, and the vehicle counts what it could not parse."""
    overrides = ["sim.time_limit_s=6"]
    vehicle, _, _ = loopback("fig3-1", "vfh", 0, overrides, tmp_path, forger=spray)
    episode, _, ref_companion = fly_over_memory(load_world("fig3-1"), "vfh",
                                                Config().with_overrides(overrides), 0)
    assert (vehicle["outcome"], vehicle["time_s"], vehicle["path_length_m"]) == (
        episode.outcome, round(episode.time_s, 3), round(episode.path_length_m, 3))
    assert vehicle["mavlink"]["setpoints"] == ref_companion.setpoints
    assert vehicle["mavlink"]["bad_data"] > 0


class Relay:
    """A UDP relay between the companion (who sends to ``port``) and the vehicle (at
    ``vehicle_port``) that holds each datagram ``delay_s`` and drops a share ``loss`` of
    them, both ways, drawn from ``seed``; counts what it forwarded and dropped."""

    def __init__(self, vehicle_port: int, delay_s: float, loss: float, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.delay_s, self.loss = delay_s, loss
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.outside = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # the companion's
        self.outside.bind(("127.0.0.1", 0))
        self.inside = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)    # towards the vehicle
        self.port = self.outside.getsockname()[1]
        self.companion = None
        self.forwarded = self.dropped = 0
        self.done = threading.Event()
        self.queue: list[tuple[float, socket.socket, bytes, tuple]] = []
        self.lock = threading.Lock()
        self.threads = [threading.Thread(target=self._listen, args=(s,), daemon=True)
                        for s in (self.outside, self.inside)]
        self.threads.append(threading.Thread(target=self._deliver, daemon=True))
        for thread in self.threads:
            thread.start()

    def _listen(self, sock: socket.socket) -> None:
        sock.settimeout(0.05)
        while not self.done.is_set():
            try:
                data, sender = sock.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            with self.lock:
                if sock is self.outside:
                    self.companion = sender
                    out, to = self.inside, self.vehicle
                else:
                    out, to = self.outside, self.companion
                if to is None or self.rng.random() < self.loss:
                    self.dropped += 1
                    continue
                self.queue.append((time.monotonic() + self.delay_s, out, data, to))

    def _deliver(self) -> None:
        while not self.done.wait(0.002):
            now = time.monotonic()
            with self.lock:
                due = [q for q in self.queue if q[0] <= now]
                self.queue = [q for q in self.queue if q[0] > now]
            for _, out, data, to in due:
                with suppress(OSError):
                    out.sendto(data, to)
                self.forwarded += 1

    def close(self) -> None:
        self.done.set()
        for thread in self.threads:
            thread.join()
        self.outside.close()
        self.inside.close()


def realtime(world: str, planner: str, seed: int, overrides: list[str], tmp_path, *,
             kill_after_s: float | None = None, relay: dict | None = None):
    """``sonarnav sim`` and ``sonarnav companion`` in real time over UDP loopback; the
    companion killed (SIGKILL) ``kill_after_s`` after it started, or its datagrams sent
    through a ``Relay(**relay)``. The vehicle's JSON, the companion's (None if killed)
    and the relay."""
    world_obj = load_world(world)
    port = free_port()
    sets = ["--set", *overrides] if overrides else []
    sim = subprocess.Popen(
        [sys.executable, "-m", "sonarnav", "sim", "--mavlink", f"udpin:127.0.0.1:{port}",
         "--world", world, "--seed", str(seed), "--json", "--wait", "60", *sets],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    companion = hop = None
    try:
        assert "vehicle on" in sim.stderr.readline()
        hop = Relay(port, **relay) if relay else None
        target = hop.port if hop else port
        companion = subprocess.Popen(
            [sys.executable, "-m", "sonarnav", "companion", "--connect",
             f"udpout:127.0.0.1:{target}", "--planner", planner, "--goal",
             *map(str, world_obj.goal), "--bounds", *map(str, world_obj.bounds),
             "--seed", str(seed), "--json", *sets], cwd=tmp_path, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, start_new_session=True)
        c_out = None
        if kill_after_s is not None:
            time.sleep(kill_after_s)
            assert companion.poll() is None, "the companion ended before it was killed"
            os.killpg(companion.pid, signal.SIGKILL)
            companion.wait()
        out, err = sim.communicate(timeout=120)
        assert sim.returncode == 0, err
        if kill_after_s is None:
            c_out, c_err = companion.communicate(timeout=60)
            assert companion.returncode == 0, c_err
            c_out = json.loads(c_out)
        return json.loads(out), c_out, hop
    finally:
        if hop is not None:
            hop.close()
        for process in (sim, companion):
            if process is not None and process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


def test_a_companion_killed_mid_flight_leaves_the_vehicle_hovering_unharmed(tmp_path):
    """Killed 6 s into a 14 s real-time flight in fig3-1 (warm-up included): the vehicle
    hovers 0.5 s after the last setpoint, as PX4's offboard-loss default does, and is
    still clear of everything at the time limit."""
    vehicle, _, _ = realtime("fig3-1", "vfh-star", 0, ["sim.time_limit_s=14"], tmp_path,
                             kill_after_s=6.0)
    assert vehicle["outcome"] == "timeout" and not vehicle["collided"]
    assert vehicle["mavlink"]["setpoint_timeouts"] >= 1
    assert vehicle["min_clearance_m"] > 0
    assert 0 < vehicle["steps"] < 14 * 5          # setpoints stopped with the companion


def test_a_link_with_200_ms_delay_and_10_percent_loss_still_ends_cleanly(tmp_path):
    """Through a relay that holds every datagram 200 ms and drops one in ten, both ways:
    both ends finish their flight without an error and count what the link cost (the
    outcome itself is measured, not asserted: docs/tools/mavlink.md)."""
    vehicle, companion, hop = realtime("fig3-1", "vfh-star", 0, ["sim.time_limit_s=8"],
                                       tmp_path, relay={"delay_s": 0.2, "loss": 0.1})
    assert vehicle["outcome"] in ("reached", "timeout", "trapped", "collision")
    assert hop.dropped > 0 and hop.forwarded > 10 * hop.dropped / 2
    latency = vehicle["mavlink"]["realtime"]["setpoint_latency_ms"]["median"]
    assert latency >= 200                          # the relay's delay is in it
    assert companion["setpoints"] > vehicle["steps"] > 0     # some were lost on the way


# ------------------------------------------------------------------------ the geofence

def _companion(bounds, margin=0.0, planner="vfh", goal=(12.0, 9.0)):
    vehicle_end, companion_end = memory_pair(VEHICLE_ID, COMPANION_ID)
    config = Config()
    return Companion(companion_end, make_planner(planner, config), config, goal,
                     bounds, lockstep=True, fence_margin_m=margin), vehicle_end, config


def test_the_fence_speed_stops_the_vehicle_at_the_fence_by_hand():
    """Fence = bounds less radius + margin; a heading towards it may keep the speed that
    stops there (v·T + v²/2a = d); beyond it, only a heading back in moves."""
    companion, _, config = _companion((0.0, 0.0, 10.0, 10.0), margin=0.2)
    r = config.vehicle.radius_m
    a, period = config.vehicle.max_accel_mps2, config.sim.planner_period_s
    x = 10.0 - r - 0.2 - 1.0                          # 1 m short of the east fence
    state = VehicleState(x, 5.0, 0.0)
    assert companion.fence_speed(state, 0.0) == pytest.approx(stopping_speed(1.0, a, period))
    assert companion.fence_speed(state, np.pi) == pytest.approx(
        stopping_speed(x - r - 0.2, a, period))       # the west fence, farther away
    north_east = companion.fence_speed(state, np.pi / 4)   # 1 m east = sqrt(2) m along
    assert north_east == pytest.approx(stopping_speed(np.sqrt(2.0), a, period))
    beyond = VehicleState(10.0 - r, 5.0, 0.0)         # 0.2 m past the east fence
    assert companion.fence_speed(beyond, 0.0) == 0.0             # farther out: none
    assert companion.fence_speed(beyond, 0.4 * np.pi) == 0.0     # north, a little out: none
    assert companion.fence_speed(beyond, np.pi) == pytest.approx(    # back in: to the west
        stopping_speed((10.0 - r) - (r + 0.2), a, period))
    with pytest.raises(ValueError, match="no room inside the geofence"):
        _companion((0.0, 0.0, 0.5, 10.0))


def test_the_fenced_command_limits_along_the_heading_and_the_nose():
    """1 m short of the east fence: a command east is slowed to the speed that stops
    there; a command west with the nose still east is slowed too (the vehicle flies
    along its nose while it turns); faster than the limit already, it stops; a slow
    command, or one along the fence with the nose along it, passes unchanged."""
    companion, _, config = _companion((0.0, 0.0, 10.0, 10.0))
    a, period = config.vehicle.max_accel_mps2, config.sim.planner_period_s
    x = 10.0 - config.vehicle.radius_m - 1.0
    limit = stopping_speed(1.0, a, period)
    east = VehicleState(x, 5.0, 0.0, speed=0.5)
    assert companion.fenced_command(east, Command(0.0, 9.0)) == Command(0.0, limit)
    assert companion.fenced_command(east, Command(np.pi, 9.0)) == Command(np.pi, limit)
    fast = VehicleState(x, 5.0, 0.0, speed=limit + 0.1)
    assert companion.fenced_command(fast, Command(0.0, 9.0)) == Command(0.0, 0.0)
    assert companion.fenced_command(east, Command(0.0, limit / 2)) == Command(0.0, limit / 2)
    north = VehicleState(x, 5.0, np.pi / 2)
    assert companion.fenced_command(north, Command(np.pi / 2, 1.0)) == Command(np.pi / 2, 1.0)
    assert companion.fenced == 3


def test_a_goal_beyond_the_fence_stops_the_vehicle_at_it():
    """An empty 20 × 10 m hall, the goal at x = 18 m and the companion's map area cut at
    x = 8 m: the vehicle stops at the fence, never crosses it, and says so."""
    world = ShapeWorld("hall", "map", "", (0.0, 0.0, 20.0, 10.0), 0.1, Pose(2.0, 5.0, 0.0),
                       (18.0, 5.0), ()).build()
    companion, vehicle_end, config = _companion((0.0, 0.0, 8.0, 10.0), goal=(18.0, 5.0))
    config = config.with_overrides(["sim.time_limit_s=20"])
    said = []
    companion.say = said.append
    vehicle_end.pump = companion.poll
    vehicle = MavlinkVehicle(world, config, vehicle_end, lockstep=True)
    xs = watch(vehicle, lambda v: v.state.x)
    companion.heartbeat()
    vehicle.wait_for_companion(1.0)
    episode = vehicle.fly(np.random.default_rng(0))
    fence_x = 8.0 - config.vehicle.radius_m
    assert episode.outcome == "timeout" and not episode.collided
    assert max(xs) <= fence_x + 1e-6 and max(xs) > fence_x - 0.5
    assert companion.fenced > 0 and companion.summary()["fenced"] == companion.fenced
    assert said.count("geofence: held at the edge of the map area") == 1


@pytest.mark.parametrize("extra, option, says", [
    (["--fence-margin", "-0.1"], "--fence-margin", ">= 0 m"),
    (["--fence-margin", "nan"], "--fence-margin", ">= 0 m"),
    (["--bounds", "0", "0", "0.5", "11"], "--bounds", "no room inside the geofence"),
    (["--fence-margin", "6"], "--bounds", "no room inside the geofence"),
])
def test_a_fence_with_no_room_is_one_line_before_connecting(extra, option, says, capsys,
                                                            monkeypatch):
    from sonarnav.cli import main
    from sonarnav.mavlink import link

    def no_link(*args, **kwargs):
        raise AssertionError("connected before the options were checked")

    monkeypatch.setattr(link, "connect", no_link)
    assert main(["companion", "--connect", "udpout:127.0.0.1:9", "--goal", "12", "9",
                 "--bounds", "0", "0", "14", "11", *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"sonarnav: error: {option}"), err
    assert says in err, err
