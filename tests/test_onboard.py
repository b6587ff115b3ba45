"""The on-board stack (``onboard.Autopilot``) sees what a real vehicle sees: body-frame
measurements, odometry and its own map. Nothing on board — monitor, pose estimator,
map, planner — can reach the world or the true pose; the known pose of the thesis is a
positioning fix handed over with the odometry, and only with
``localization.method = truth``."""

import gc
import types

import numpy as np
import pytest

from sonarnav import Config, load_world, make_planner
from sonarnav.onboard.autopilot import Autopilot
from sonarnav.planning.checker import _truth_forbidden
from sonarnav.sim.simulator import Simulator
from sonarnav.types import VehicleState
from sonarnav.world import World

ON_BOARD = ("on_odometry", "on_measurements", "on_altitude", "decide")


def flight(*overrides: str, seconds: float = 6.0, planner: str = "vfh-star") -> Simulator:
    config = Config().with_overrides([f"sim.time_limit_s={seconds}", *overrides])
    return Simulator(load_world("fig3-1"), make_planner(planner, config), config)


def reachable(root, limit: int = 200_000) -> list:
    """Every object reachable from ``root`` through references (breadth first): what it
    holds, not the modules it may call (a function's globals, a module, a class)."""
    seen, queue, out = {id(root)}, [root], []
    while queue and len(out) < limit:
        obj = queue.pop()
        out.append(obj)
        refs = ([c.cell_contents for c in obj.__closure__ or ()] + list(obj.__defaults__ or ())
                if isinstance(obj, types.FunctionType) else gc.get_referents(obj))
        for ref in refs:
            if id(ref) not in seen and not isinstance(ref, (type, types.ModuleType)):
                seen.add(id(ref))
                queue.append(ref)
    return out


@pytest.mark.parametrize("method", ["dead-reckoning", "nn-correction", "particle-filter"])
@pytest.mark.parametrize("planner", ["vfh-star", "vfh-star-global", "bendy-ruler", "rrt-connect"])
def test_nothing_on_board_reads_the_world_or_holds_the_true_state(method, planner,
                                                                     monkeypatch):
    sim = flight(f"localization.method={method}", "faults.failsafe=true", planner=planner)
    for name in ON_BOARD:                       # the world is unreadable while on board
        real = getattr(Autopilot, name)

        def guarded(self, *args, _real=real, **kwargs):
            with _truth_forbidden():
                return _real(self, *args, **kwargs)

        monkeypatch.setattr(Autopilot, name, guarded)
    sim.reset(np.random.default_rng(3))
    samples = []
    spy = sim.autopilot.on_odometry
    sim.autopilot.on_odometry = lambda s: (samples.append(s), spy(s))[1]
    while sim.step() is None:
        if sim.tick % 50 == 1:
            held = reachable(sim.autopilot)
            assert not any(isinstance(o, (World, Simulator)) for o in held)
            assert all(o is not sim.state for o in held if isinstance(o, VehicleState))
    assert samples and all(s.fix is None for s in samples)
    assert sim.autopilot.state.pose != sim.state.pose          # it really dead-reckoned


def test_with_the_known_pose_the_estimate_is_the_truth_bit_for_bit():
    sim = flight()
    sim.reset(np.random.default_rng(0))
    while sim.step() is None:
        assert sim.autopilot.state == sim.state


def test_the_odometry_is_drawn_from_its_own_stream():
    """Dead reckoning draws the odometry's noise; the sonar noise and the flight's other
    streams are those of the known-pose flight until the estimates part."""
    known, dead = flight(seconds=0.5), flight("localization.method=dead-reckoning",
                                              seconds=0.5)
    for sim in (known, dead):
        sim.reset(np.random.default_rng(5))
    readings = {id(sim): [] for sim in (known, dead)}
    for sim in (known, dead):
        sim.recorders.append(type("R", (), {
            "on_tick": lambda *a: None, "on_decision": lambda *a: None,
            "close": lambda *a: None,
            "on_reading": lambda self, r, sim=sim: readings[id(sim)].append(r.range_m)})())
        sim.step()                      # the first sonar tick: the same pose, the same draws
    first = [readings[id(s)] for s in (known, dead)]
    assert first[0] == first[1] and first[0]


def test_the_pose_error_is_that_of_the_trace():
    """``Episode.pose_error`` against the trace's true and estimated positions, at each
    tick and at the end: the root mean square, the largest, and the last."""
    from sonarnav import run_episode

    config = Config().with_overrides(["sim.time_limit_s=4", "localization.method=dead-reckoning",
                                      "odometry.preset=poor"])
    episode = run_episode(load_world("fig3-1"), make_planner("vfh-star", config), config,
                          np.random.default_rng(2))
    t = episode.trace
    errors = np.hypot(t.est_x - t.x, t.est_y - t.y)
    error = episode.pose_error
    assert error.ate_rmse_m == pytest.approx(np.sqrt(np.mean(errors * errors)), rel=1e-12)
    assert error.max_m == errors.max() > 0.01
    assert error.final_m == pytest.approx(errors[-1], rel=1e-12)
    known = run_episode(load_world("fig3-1"), make_planner("vfh-star", Config()),
                        Config().with_overrides(["sim.time_limit_s=4"]),
                        np.random.default_rng(2))
    assert known.pose_error.summary() == {"ate_rmse_m": 0.0, "final_m": 0.0, "max_m": 0.0}


def test_map_to_odom_composes_with_the_odometry_to_the_estimate():
    from sonarnav.geometry import Pose
    from sonarnav.types import Belief

    # odometry says (1, 0) facing +x; the estimate is (3, 4) facing +y: the correction
    # turns by 90° and moves the odom origin to (3, 3)
    belief = Belief(VehicleState(3.0, 4.0, np.pi / 2), Pose(1.0, 0.0, 0.0))
    t = belief.map_to_odom()
    assert (t.x, t.y, t.yaw) == pytest.approx((3.0, 3.0, np.pi / 2), abs=1e-12)
    same = Belief(VehicleState(1.0, 2.0, 0.3), Pose(1.0, 2.0, 0.3)).map_to_odom()
    assert (same.x, same.y, same.yaw) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_with_perfect_odometry_the_odom_frame_follows_the_truth():
    """The odom pose is the odometry integrated as measured: with perfect sensors, the
    true path up to the midpoint rule's error (ω²dt²/24 a step: micrometres here)."""
    from sonarnav.geometry import Pose

    sim = flight("localization.method=dead-reckoning", "odometry.preset=perfect",
                 seconds=4.0)
    sim.reset(np.random.default_rng(1))
    while sim.step() is None:
        odom = sim.autopilot.odom
        assert (odom.x, odom.y) == pytest.approx((sim.state.x, sim.state.y), abs=1e-5)
    known = flight(seconds=1.0)                  # the known pose: odom is the fix itself
    known.reset(np.random.default_rng(1))
    while known.step() is None:
        assert known.autopilot.odom == known.state.pose
        assert known.autopilot.belief.map_to_odom() == Pose(0.0, 0.0, 0.0)
