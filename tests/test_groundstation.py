"""A real ground station beside the companion: MAVProxy (PyPI) routes between the
simulated vehicle and the companion, as it does on a companion computer wired to a
flight controller, and logs what it sees. The lockstep flight through it is the
in-process reference's; its log holds the vehicle's heartbeat, position, attitude and
distance sensors, and the companion's setpoints on their way to the vehicle."""

import collections
import json
import os
import signal
import subprocess
import sys

import pytest

from sonarnav import Config, load_world
from sonarnav.mavlink.link import COMPANION_ID, VEHICLE_ID, mavlink
from sonarnav.mavlink.reference import fly_over_memory
from sonarnav.mavlink.wire import SONAR_IDS
from test_mavlink import free_port

pytest.importorskip("MAVProxy.mavproxy")
mavutil = pytest.importorskip("pymavlink.mavutil")


def _start(argv, cwd):
    return subprocess.Popen(argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def _stop(process):
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()


def test_mavproxy_routes_the_flight_and_sees_the_vehicle(tmp_path):
    world = load_world("fig3-1")
    vehicle_port, companion_port = free_port(), free_port()
    sim = _start([sys.executable, "-m", "sonarnav", "sim", "--mavlink",
                  f"udpin:127.0.0.1:{vehicle_port}", "--world", "fig3-1", "--seed", "1",
                  "--lockstep", "--json", "--wait", "60"], tmp_path)
    proxy = companion = None
    try:
        assert "vehicle on" in sim.stderr.readline()
        proxy = _start([sys.executable, "-m", "MAVProxy.mavproxy",
                        f"--master=udpout:127.0.0.1:{vehicle_port}",
                        f"--out=udpin:127.0.0.1:{companion_port}", "--daemon",
                        "--non-interactive", "--default-modules=link",
                        f"--state-basedir={tmp_path}", "--logfile=gcs.tlog"], tmp_path)
        companion = _start([sys.executable, "-m", "sonarnav", "companion", "--connect",
                            f"udpout:127.0.0.1:{companion_port}", "--planner", "vfh-star",
                            "--goal", *map(str, world.goal), "--bounds",
                            *map(str, world.bounds), "--seed", "1", "--lockstep", "--json"],
                           tmp_path)
        out, err = sim.communicate(timeout=240)
        c_out, c_err = companion.communicate(timeout=60)
        assert sim.returncode == 0, err
        assert companion.returncode == 0, c_err
        proxy.send_signal(signal.SIGINT)
        proxy.communicate(timeout=30)
    finally:
        for process in (sim, proxy, companion):
            if process is not None:
                _stop(process)
    vehicle = json.loads(out)
    episode, _, reference = fly_over_memory(world, "vfh-star", Config(), 1)
    assert (vehicle["outcome"], vehicle["time_s"], vehicle["path_length_m"]) == (
        episode.outcome, round(episode.time_s, 3), round(episode.path_length_m, 3))
    said = json.loads(c_out)
    assert said["decisions"] == reference.decisions

    seen = collections.Counter()
    heartbeat_types = set()
    log = mavutil.mavlink_connection(str(tmp_path / "gcs.tlog"))
    while (msg := log.recv_match()) is not None:
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = msg.get_type()
        if kind == "DISTANCE_SENSOR":
            kind = f"DISTANCE_SENSOR {msg.id}"
        if kind == "HEARTBEAT" and source == VEHICLE_ID:
            heartbeat_types.add(msg.type)
        seen[source, kind] += 1
    assert heartbeat_types == {mavlink.MAV_TYPE_QUADROTOR}
    for kind in ("LOCAL_POSITION_NED", "ATTITUDE",
                 *(f"DISTANCE_SENSOR {SONAR_IDS[s]}" for s in ("forward", "pan", "down"))):
        assert seen[VEHICLE_ID, kind] > 100, kind
    assert seen[COMPANION_ID, "SET_POSITION_TARGET_LOCAL_NED"] == said["setpoints"] \
        == vehicle["steps"]                      # every setpoint went through it
