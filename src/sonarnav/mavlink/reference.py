"""The in-process reference of a MAVLink flight: the simulated vehicle and the companion
in one process, joined by ``link.memory_pair``.

Every message is packed and parsed by pymavlink exactly as over UDP — so the float32
fields, the whole centimetres and the millisecond stamps of the wire are all there — and
the two take turns in the lockstep order (the companion handles what it has whenever
the vehicle waits for an answer). A lockstep flight over UDP loopback between two
processes must give exactly this flight (``tests/test_mavlink.py``); how far both are
from the plain in-process ``run_episode`` is the cost of the wire itself.
"""

from __future__ import annotations

import numpy as np

from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.mavlink.companion import Companion
from sonarnav.mavlink.link import COMPANION_ID, VEHICLE_ID, memory_pair
from sonarnav.mavlink.vehicle import MavlinkVehicle
from sonarnav.planning import make_planner
from sonarnav.recording.mcap_recorder import McapRecorder
from sonarnav.sim.episode import Episode


def fly_over_memory(world, planner: str, config: Config, seed: int,
                    start: Pose | None = None, goal=None,
                    recorder: McapRecorder | None = None
                    ) -> tuple[Episode, MavlinkVehicle, Companion]:
    """Fly ``planner`` in ``world`` over an in-memory MAVLink link in lockstep, the
    companion recording to ``recorder`` if given (closed at the end); the episode, the
    vehicle and the companion (for their counters)."""
    start = start if start is not None else world.start
    goal = goal if goal is not None else world.goal
    vehicle_end, companion_end = memory_pair(VEHICLE_ID, COMPANION_ID)
    companion = Companion(companion_end, make_planner(planner, config), config, goal,
                          world.bounds, seed=seed, lockstep=True, recorder=recorder)
    vehicle_end.pump = companion.poll
    vehicle = MavlinkVehicle(world, config, vehicle_end, lockstep=True)
    companion.heartbeat()
    vehicle.wait_for_companion(1.0)
    episode = vehicle.fly(np.random.default_rng(seed), start, goal)
    companion.poll()
    if recorder is not None:
        recorder.close(companion.outcome)
    return episode, vehicle, companion
