"""MAVLink faults between the simulated vehicle and the companion, over UDP loopback:
noise on the vehicle's port, the companion killed mid-flight, a link that delays and
loses messages. The flights of ``tests/test_mavlink.py``'s ``loopback``."""

import socket
import threading

import numpy as np
import pytest

pytest.importorskip("pymavlink")

from sonarnav import Config, load_world
from sonarnav.mavlink.reference import fly_over_memory
from test_mavlink import loopback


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
