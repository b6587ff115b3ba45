"""Real-time MAVLink flights against lockstep (docs/tools/mavlink.md, "Real time").

Each flight is the two commands of the loopback demo without ``--lockstep``
(``sonarnav sim --mavlink udpin:…`` and ``sonarnav companion --connect udpout:…``), one
flight at a time; beside it, the lockstep flight of the same world, planner and seed
(``mavlink.reference.fly_over_memory``, which the lockstep loopback equals exactly).
Prints one JSON line per flight: outcome and time of both, the vehicle's message rates,
setpoint latency and TIMESYNC round trip, and the companion's decisions.

    python docs/scripts/measure_mavlink_realtime.py [WORLD:PLANNER:SEED ...]
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import tempfile

from sonarnav import Config, load_world
from sonarnav.mavlink.reference import fly_over_memory

FLIGHTS = ["fig3-1:vfh-star:0", "fig3-1:vfh-star:1", "fig3-1:bendy-ruler:0",
           "fig3-1:bendy-ruler:1", "long-wall:vfh-star:0", "long-wall:vfh-star:1",
           "long-wall:bendy-ruler:1"]


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def real_time(world: str, planner: str, seed: int, cwd: str) -> tuple[dict, dict]:
    w = load_world(world)
    port = free_port()
    sim = subprocess.Popen(
        [sys.executable, "-m", "sonarnav", "sim", "--mavlink", f"udpin:127.0.0.1:{port}",
         "--world", world, "--seed", str(seed), "--json"], cwd=cwd,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    companion = None
    try:
        assert "vehicle on" in sim.stderr.readline()
        companion = subprocess.Popen(
            [sys.executable, "-m", "sonarnav", "companion", "--connect",
             f"udpout:127.0.0.1:{port}", "--planner", planner,
             "--goal", *map(str, w.goal), "--bounds", *map(str, w.bounds),
             "--seed", str(seed), "--json"], cwd=cwd, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, start_new_session=True)
        out, _ = sim.communicate(timeout=300)
        c_out, _ = companion.communicate(timeout=60)
        return json.loads(out), json.loads(c_out)
    finally:
        for process in (sim, companion):
            if process is not None and process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


def main(flights: list[str]) -> None:
    with tempfile.TemporaryDirectory() as cwd:
        for flight in flights:
            world, planner, seed = flight.split(":")
            vehicle, companion = real_time(world, planner, int(seed), cwd)
            lockstep, _, _ = fly_over_memory(load_world(world), planner, Config(), int(seed))
            rt = vehicle["mavlink"]["realtime"]
            print(json.dumps({
                "flight": flight,
                "real_time": [vehicle["outcome"], vehicle["time_s"], vehicle["path_length_m"]],
                "lockstep": [lockstep.outcome, round(lockstep.time_s, 3),
                             round(lockstep.path_length_m, 3)],
                "decisions": companion["decisions"],
                "due": int(vehicle["time_s"] / Config().sim.planner_period_s) + 1,
                "received": [companion["received"], vehicle["mavlink"]["sent"]],
                "setpoint_timeouts": vehicle["mavlink"].get("setpoint_timeouts", 0),
                **{k: rt[k] for k in ("sent_hz", "received_hz", "setpoint_latency_ms",
                                      "timesync_rtt_ms")}}), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or FLIGHTS)
