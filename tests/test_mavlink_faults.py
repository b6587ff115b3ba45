"""MAVLink faults between the simulated vehicle and the companion, over UDP loopback:
noise on the vehicle's port, the companion killed mid-flight, a link that delays and
loses messages. The flights of ``tests/test_mavlink.py``'s ``loopback``."""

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
from sonarnav.mavlink.reference import fly_over_memory
from test_mavlink import free_port, loopback


def spray(port: int, seed: int = 0):
    """From another socket: random bytes (1-280 of them, now and then starting with a
    MAVLink 1 or 2 start byte so the parser takes them for a frame) every 5 ms to
    ``port``, until the returned ``stop`` is called."""
    rng = np.random.default_rng(seed)
    done = threading.Event()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sent = [0]

    def send():
        while not done.wait(0.005):
            data = bytearray(rng.integers(0, 256, int(rng.integers(1, 281)), dtype=np.uint8))
            if rng.random() < 0.5:
                data[0] = 0xFD if rng.random() < 0.5 else 0xFE
            sock.sendto(bytes(data), ("127.0.0.1", port))
            sent[0] += 1

    thread = threading.Thread(target=send, daemon=True)
    thread.start()

    def stop():
        done.set()
        thread.join()
        sock.close()
        assert sent[0] > 100

    return stop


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
