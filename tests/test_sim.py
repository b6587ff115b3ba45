import math

import numpy as np
import pytest

from sonarnav.config import Config
from sonarnav.geometry import GridGeometry, Pose
from sonarnav.planning import Decision, make_planner
from sonarnav.sim import EpisodeError, run_episode
from sonarnav.types import Command
from sonarnav.world import World


def box_world(width=14.0, height=6.0, res=0.05, walls=()):
    """A walled box; ``walls`` are (x0, y0, x1, y1) solid rectangles (m)."""
    g = GridGeometry.covering(0.0, 0.0, width, height, res)
    xs, ys = g.cell_to_world(*np.meshgrid(np.arange(g.width), np.arange(g.height)))
    occ = np.zeros(g.shape, dtype=bool)
    for x0, y0, x1, y1 in walls:
        occ |= (xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)
    return World(occ, g, name="box")


def config(**sim):
    c = Config()
    return c.with_overrides([f"sim.{k}={v}" for k, v in sim.items()]) if sim else c


def test_straight_flight_in_an_empty_world_matches_the_kinematics():
    world = box_world()
    cfg = config()
    ep = run_episode(world, make_planner("vff", cfg), cfg, np.random.default_rng(0),
                     start=Pose(1.0, 3.0, 0.0), goal=(11.0, 3.0))
    assert ep.outcome == "reached" and ep.reached and not ep.collided
    v, a, tol = cfg.vehicle.max_speed_mps, cfg.vehicle.max_accel_mps2, cfg.sim.goal_tolerance_m
    # accelerate for v/a seconds covering v²/2a, then cruise the rest of 10 m − tolerance
    expected = v / a + (10.0 - tol - v * v / (2 * a)) / v
    assert ep.time_s == pytest.approx(expected, abs=0.05)
    assert ep.path_length_m == pytest.approx(10.0 - tol, abs=0.03)
    assert abs(ep.trace.y[-1] - 3.0) < 1e-9           # never deviated
    assert ep.steps == math.ceil(ep.time_s / cfg.sim.planner_period_s)


def test_a_thin_wall_is_not_jumped_by_a_fast_small_disc():
    # a single 0.05 m cell thick wall across the box at x = 6 m; a 0.01 m disc moving
    # 0.15 m per 0.1 s tick would pass it if only the tick end points were checked
    world = box_world(walls=[(5.99, 0.0, 6.04, 6.0)])
    cfg = config().with_overrides(["planner.vff_repulsion=0", "sim.physics_dt_s=0.1",
                                   "sonar.period_s=0.1", "vehicle.radius_m=0.01"])
    ep = run_episode(world, make_planner("vff", cfg), cfg, np.random.default_rng(1),
                     start=Pose(1.0, 3.0, 0.0), goal=(11.0, 3.0))
    assert ep.outcome == "collision" and ep.collided
    # the wall is the cell column [6.00, 6.05] m: contact when the disc centre reaches
    # 6.00 − 0.01 m, detected within one tick
    v, a = cfg.vehicle.max_speed_mps, cfg.vehicle.max_accel_mps2
    contact = v / a + (6.0 - 0.01 - 1.0 - v * v / (2 * a)) / v
    assert ep.time_s == pytest.approx(contact, abs=0.15)


def test_same_seed_same_trace_other_seed_other_noise():
    world = box_world(walls=[(6.0, 1.5, 6.4, 4.5)])
    cfg = config(time_limit_s=6)
    runs = [run_episode(world, make_planner("vff", cfg), cfg, np.random.default_rng(s),
                        start=Pose(1.0, 3.0, 0.0), goal=(11.0, 3.0)) for s in (7, 7, 8)]
    a, b, c = (r.trace for r in runs)
    for name in ("t", "x", "y", "yaw", "speed", "altitude"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert [r.range_m for r in a.readings] == pytest.approx([r.range_m for r in b.readings],
                                                            nan_ok=True)
    assert np.array_equal(runs[0].grid.counts, runs[1].grid.counts)
    ranges_a = np.array([r.range_m for r in a.readings])
    ranges_c = np.array([r.range_m for r in c.readings])
    n = min(len(ranges_a), len(ranges_c))
    assert not np.allclose(ranges_a[:n], ranges_c[:n], equal_nan=True)


class Hover:
    """A planner that only hovers: the episode must end as trapped."""

    name = "hover"

    def reset(self, rng):
        self.calls = 0

    def decide(self, observation):
        self.calls += 1
        return Decision(Command(heading=observation.pose.yaw, speed=0.0), trapped=True)


def test_no_progress_ends_as_trapped_and_time_limit_as_timeout():
    world = box_world()
    cfg = config(trapped_time_s=3, time_limit_s=60)
    planner = Hover()
    ep = run_episode(world, planner, cfg, np.random.default_rng(0),
                     start=Pose(1.0, 3.0, 0.0), goal=(11.0, 3.0))
    assert ep.outcome == "trapped"
    assert ep.time_s == pytest.approx(3.0, abs=0.011)
    assert ep.trapped_count == planner.calls == ep.steps
    cfg = config(trapped_time_s=30, time_limit_s=2)
    ep = run_episode(world, Hover(), cfg, np.random.default_rng(0),
                     start=Pose(1.0, 3.0, 0.0), goal=(11.0, 3.0))
    assert ep.outcome == "timeout" and ep.time_s == pytest.approx(2.0, abs=0.011)


def test_altitude_is_held_and_its_error_recorded():
    world = box_world()
    cfg = config(time_limit_s=10)
    ep = run_episode(world, Hover(), cfg, np.random.default_rng(3),
                     start=Pose(1.0, 3.0, 0.0), goal=(11.0, 3.0))
    err = ep.trace.altitude_error
    assert np.allclose(err, ep.trace.altitude - cfg.vehicle.altitude_m)
    assert 0 < np.max(np.abs(err)) < 0.2             # disturbed, but held


def test_bad_start_and_goal_are_rejected():
    world = box_world(walls=[(6.0, 1.5, 6.4, 4.5)])
    cfg = config()
    planner = make_planner("vff", cfg)
    rng = np.random.default_rng(0)
    with pytest.raises(EpisodeError, match="inside or touching an obstacle"):
        run_episode(world, planner, cfg, rng, start=Pose(6.2, 3.0), goal=(11, 3))
    with pytest.raises(EpisodeError, match=r"start .* outside the map"):
        run_episode(world, planner, cfg, rng, start=Pose(-1.0, 3.0), goal=(11, 3))
    with pytest.raises(EpisodeError, match=r"goal .* outside the map"):
        run_episode(world, planner, cfg, rng, start=Pose(1.0, 3.0), goal=(30, 3))
