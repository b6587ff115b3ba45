"""Sensor faults (sensing.faults) and the fail-safe monitor (onboard.monitor): each fault is
injected as configured, detected from what the vehicle sees, and flown through safely;
with no fault configured nothing changes."""

import dataclasses
import math

import numpy as np
import pytest

from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.config import ConfigError
from sonarnav.onboard.monitor import (
    ALTITUDE_READINGS,
    CROSSTALK_COINCIDENT,
    DEGRADED_SPEED,
    DROPOUT_READINGS,
    STUCK_READINGS,
    SensorMonitor,
)
from sonarnav.sensing.array import SonarArray
from sonarnav.sensing.faults import FaultySonarArray, sonar_array
from sonarnav.sim.episode import TIMING_FIELDS
from sonarnav.sim.simulator import Simulator
from sonarnav.types import Command, Reading, VehicleState


def faulty(*overrides: str, time_limit_s: float = 15) -> Config:
    """The monitor on (it is off by default), then ``overrides``."""
    return Config().with_overrides(["faults.failsafe=true", *overrides,
                                    f"sim.time_limit_s={time_limit_s}"])


def fly(config: Config, world: str = "perpendicular-wall", seed: int = 0) -> Simulator:
    sim = Simulator(load_world(world), make_planner("vfh-star", config), config)
    sim.reset(np.random.default_rng(seed))
    while sim.step() is None:
        pass
    return sim


def readings_of(config: Config, world: str = "room") -> list[Reading]:
    """The readings of the first 3 s of a flight."""
    config = config.with_overrides(["sim.time_limit_s=3"])
    episode = run_episode(load_world(world), make_planner("vfh-star", config), config,
                          np.random.default_rng(1), record=True)
    assert episode.trace is not None
    return episode.trace.readings


# ----------------------------------------------------------------- no fault, no change

def test_without_faults_the_array_is_the_healthy_one():
    assert type(sonar_array(Config())) is SonarArray
    assert type(sonar_array(faulty("faults.crosstalk_p=0.1"))) is FaultySonarArray


def test_the_monitor_changes_nothing_in_a_healthy_flight():
    # close quarters: a wide beam yawing in a corner keeps one echo, which is not "stuck"
    world = "close-quarters"
    on = run_episode(load_world(world), make_planner("vfh-star", faulty()), faulty(),
                     np.random.default_rng(3))
    off_config = faulty("faults.failsafe=false")
    off = run_episode(load_world(world), make_planner("vfh-star", off_config), off_config,
                      np.random.default_rng(3))
    assert on.trace is not None and off.trace is not None
    untimed = [f.name for f in dataclasses.fields(on.stats) if f.name not in TIMING_FIELDS]
    assert [getattr(on.stats, f) for f in untimed] == [getattr(off.stats, f) for f in untimed]
    assert np.array_equal(on.trace.x, off.trace.x) and np.array_equal(on.grid.counts,
                                                                      off.grid.counts)


def test_fault_keys_are_validated():
    with pytest.raises(ConfigError, match="faults.stuck_sonar must be one of none, forward, "
                                          "pan, got 'side'"):
        Config().with_overrides(["faults.stuck_sonar=side"])
    with pytest.raises(ConfigError, match=r"faults.crosstalk_p must be a finite number in "
                                          r"\[0, 1\]"):
        Config().with_overrides(["faults.crosstalk_p=2"])


# ----------------------------------------------------------------- injection

def test_a_stuck_sonar_reports_one_range_after_onset():
    config = faulty("faults.stuck_sonar=pan", "faults.stuck_range_m=2.5", "faults.onset_s=1",
                    "faults.failsafe=false")
    pan = [r for r in readings_of(config) if r.sonar == "pan"]
    assert {r.range_m for r in pan if r.t_s >= 1} == {2.5}
    assert len({r.range_m for r in pan if r.t_s < 1}) > 3


def test_a_dead_pan_servo_holds_the_beam():
    config = faulty("faults.dead_pan=true", "faults.pan_stuck_deg=40", "faults.failsafe=false")
    array = sonar_array(config)
    assert array.pan_angle(0.3) == array.pan_angle(0.8) == pytest.approx(math.radians(40))


def test_dropout_bursts_silence_both_sonars_for_their_length():
    array = sonar_array(faulty("faults.dropout_rate_hz=0.5", "faults.dropout_burst_s=1"))
    assert isinstance(array, FaultySonarArray)
    array.reset(np.random.default_rng(0))
    t = np.arange(0, 200, 0.05)
    silent = np.array([array.in_dropout(s) for s in t])
    starts = np.flatnonzero(np.diff(silent.astype(int)) == 1)
    assert 50 < len(starts) < 150                    # ≈ 0.5 Hz × 200 s, minus the bursts
    assert silent.mean() == pytest.approx(1 / 3, abs=0.08)   # 1 s on per 2 s off


def test_cross_talk_copies_the_other_sonar_range():
    config = faulty("faults.crosstalk_p=0.5", "faults.failsafe=false")
    pairs = {}
    for r in readings_of(config):
        pairs.setdefault(r.t_s, {})[r.sonar] = r
    copied = [p for p in pairs.values() if len(p) == 2
              and math.isfinite(p["pan"].range_m)
              and p["pan"].range_m == p["forward"].range_m
              and abs(p["pan"].heading - p["forward"].heading) > 1.2]
    assert len(copied) > 5


# ----------------------------------------------------------------- detection

def _reading(t, sonar, rng_m, x=0.0, heading=0.0):
    return Reading(t, sonar, x, 0.0, heading, rng_m)


class _Grid:
    """A stand-in certainty grid: every cell occupied (an echo is always expected)."""

    def __init__(self):
        from sonarnav.geometry import GridGeometry

        self.geometry = GridGeometry(-10, -10, 0.5, 40, 40)
        self.counts = np.full((40, 40), 20)
        self.threshold = 10


def test_a_stuck_sonar_is_quarantined_once_the_vehicle_has_moved():
    from sonarnav.geometry import Pose

    monitor = SensorMonitor(Config())
    grid, sweep = _Grid(), SonarArray()
    for i in range(STUCK_READINGS):       # the same range while flying 0.05 m per reading
        t = i * 0.05
        kept = monitor.filter([_reading(t, "forward", 2.0, x=0.05 * i),
                               _reading(t, "pan", 1.0 + 0.1 * (i % 7), x=0.05 * i,
                                        heading=sweep.pan_angle(t))],
                              Pose(0.05 * i, 0, 0), grid, t)
    assert [d.what for d in monitor.detections] == ["stuck"]
    assert [r.sonar for r in kept] == ["pan"]
    command = monitor.limit(Command(0.0, 1.5), VehicleState(0, 0, 0), 1.0, 0.2)
    assert command.speed == pytest.approx(DEGRADED_SPEED * Config().vehicle.max_speed_mps)


def test_a_hovering_vehicle_does_not_call_a_steady_range_stuck():
    from sonarnav.geometry import Pose

    monitor = SensorMonitor(Config())
    for i in range(3 * STUCK_READINGS):
        monitor.filter([_reading(i * 0.05, "forward", 2.0)], Pose(0, 0, 0), _Grid(), i * 0.05)
    assert not monitor.detections
    healthy = Command(0.3, 1.2)
    assert monitor.limit(healthy, VehicleState(0, 0, 0), 5.0, 0.2) is healthy


def test_a_dead_pan_servo_is_detected_and_the_vehicle_looks_around():
    sim = fly(faulty("faults.dead_pan=true", "faults.onset_s=1", time_limit_s=8), world="room")
    assert any(d.what == "pan-dead" for d in sim.autopilot.monitor.detections)
    assert sim.outcome != "collision"


def test_dropouts_with_an_echo_on_the_map_make_the_vehicle_hover():
    from sonarnav.geometry import Pose

    monitor = SensorMonitor(Config())
    for i in range(DROPOUT_READINGS):
        kept = monitor.filter([_reading(i * 0.05, "forward", math.nan)], Pose(0, 0, 0),
                              _Grid(), i * 0.05)
    assert [d.what for d in monitor.detections] == ["dropout"]
    assert kept == []                               # silent readings no longer erase
    assert monitor.limit(Command(1.0, 1.5), VehicleState(0, 0, 0.4), 0.25, 0.2) == \
        Command(heading=0.4, speed=0.0)


def test_cross_talk_is_detected_and_the_sonars_fire_alternately():
    from sonarnav.geometry import Pose

    monitor = SensorMonitor(Config())
    for i in range(CROSSTALK_COINCIDENT):
        monitor.filter([_reading(i * 0.05, "forward", 2.0 + i / 10),
                        _reading(i * 0.05, "pan", 2.0 + i / 10, heading=1.5)],
                       Pose(0, 0, 0), _Grid(), i * 0.05)
    assert monitor.alternate and [d.what for d in monitor.detections] == ["crosstalk"]
    sim = fly(faulty("faults.crosstalk_p=0.4", time_limit_s=6), world="room")
    assert sim.sonars.alternate


def test_a_silent_downward_sonar_lands_the_vehicle_with_outcome_failsafe():
    monitor = SensorMonitor(Config())
    assert all(not monitor.altitude_ok(math.nan, 0.05 * i) for i in range(ALTITUDE_READINGS))
    assert monitor.landed
    sim = fly(faulty("faults.downward_failed=true", "faults.onset_s=2"))
    assert sim.outcome == "failsafe"
    assert 2.0 < sim.t_s < 4.0
    assert sim.episode().stats.outcome == "failsafe"


def test_a_stuck_sonar_would_fly_into_the_wall_and_the_failsafe_prevents_it():
    fault = "faults.stuck_sonar=forward"
    unsafe = fly(faulty(fault, "faults.onset_s=2", "faults.failsafe=false"), seed=1)
    safe = fly(faulty(fault, "faults.onset_s=2", time_limit_s=30), seed=1)
    assert unsafe.outcome == "collision"
    assert safe.outcome == "reached"
    assert any(d.what == "stuck" for d in safe.autopilot.monitor.detections)


# ----------------------------------------------------------------- dropout bursts (issue 18)

def test_a_silent_sonar_is_trusted_while_the_other_one_returns():
    # a burst silences both sonars: with the other one hearing echoes, a silent sonar
    # is looking at open space (or at a map that is wrong there), so its reading erases
    # and it neither counts towards a burst nor holds the vehicle, even after a burst
    from sonarnav.geometry import Pose

    monitor, sweep = SensorMonitor(Config()), SonarArray()
    grid, t = _Grid(), 0.0

    def tick(forward_m: float, pan_m: float) -> list[Reading]:
        return monitor.filter([_reading(t, "forward", forward_m),
                               _reading(t, "pan", pan_m, heading=sweep.pan_angle(t))],
                              Pose(0, 0, 0), grid, t)

    for _ in range(DROPOUT_READINGS):                   # a burst against a mapped echo
        tick(math.nan, math.nan)
        t += 0.05
    assert [d.what for d in monitor.detections] == ["dropout"]
    t += 1.0                                            # after the burst and its hold
    for _ in range(4 * DROPOUT_READINGS):
        kept = tick(math.nan, 1.5)
        assert [r.sonar for r in kept] == ["forward", "pan"]
        t += 0.05
    assert len(monitor.detections) == 1
    healthy = Command(0.3, 1.2)
    assert monitor.limit(healthy, VehicleState(0, 0, 0), t, 0.2).speed > 0


def test_silence_of_both_sonars_is_still_distrusted_after_a_burst():
    from sonarnav.geometry import Pose

    monitor = SensorMonitor(Config())
    grid = _Grid()
    for i in range(DROPOUT_READINGS):
        monitor.filter([_reading(i * 0.05, "forward", math.nan),
                        _reading(i * 0.05, "pan", math.nan)], Pose(0, 0, 0), grid, i * 0.05)
    later = monitor.filter([_reading(5.0, "forward", math.nan),
                            _reading(5.0, "pan", math.nan)], Pose(0, 0, 0), grid, 5.0)
    assert later == []


def test_a_dropout_silences_the_one_sonar_that_fires_when_they_alternate():
    array = FaultySonarArray(Config().sonar, faulty("faults.dropout_rate_hz=0.5").faults)
    array.reset(np.random.default_rng(0))
    array.alternate = True
    t = array._next_burst_s + 0.1                       # inside the first burst
    room = load_world("room")
    readings = array.measure(room, room.start, t, np.random.default_rng(1))
    assert len(readings) == 1 and math.isnan(readings[0].range_m)


def test_a_flight_through_dropout_bursts_reaches_the_goal():
    # course C, task 9 of `sonarnav montecarlo --worlds course-c --runs 25` (seed 0): with
    # the fail-safe it used to hover at each silent beam on a map it could no longer
    # erase and ended trapped after 82 s; the healthy flight takes 19 s
    from sonarnav.geometry import Pose

    config = faulty("faults.onset_s=5", "faults.dropout_rate_hz=0.2", time_limit_s=60)
    episode = run_episode(load_world("course-c"), make_planner("vfh-star", config), config,
                          np.random.default_rng(9188873048312171810),
                          start=Pose(0.95, 4.45, 2.40506370924819), goal=(14.75, 16.85))
    assert episode.stats.outcome == "reached"
    assert episode.stats.time_s < 45
