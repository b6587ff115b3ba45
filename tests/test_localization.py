"""Pose estimators (``sonarnav.localization``): the known pose, dead reckoning against the
closed-form arc, and the nearest-neighbour map correction on hand-built maps whose
geometry fixes all three of (x, y, yaw) (a corner) or leaves a direction free (a wall, a
corridor)."""

import math

import numpy as np
import pytest

from sonarnav.config import Config
from sonarnav.geometry import GridGeometry
from sonarnav.localization import make_estimator
from sonarnav.localization.kernels import predicted_range
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.sensing.sonar import Beam
from sonarnav.types import OdometrySample, Reading, VehicleState

START = VehicleState(1.0, 2.0, 0.3, 0.0, 1.0)


def estimator(method: str, *overrides: str):
    est = make_estimator(Config().with_overrides([f"localization.method={method}",
                                                  *overrides]))
    est.reset(np.random.default_rng(0), START)
    return est


def test_known_pose_is_the_fix_bit_for_bit_and_needs_it():
    est = estimator("truth")
    assert est.state == START
    fix = VehicleState(1.5, 2.5, -0.7, 0.9, 1.02, 0.1)
    est.predict(OdometrySample(0.01, 0.01, 99.0, 9.0, 9.0, fix=fix))
    assert est.state is fix and not est.covariance.any()
    with pytest.raises(RuntimeError, match="needs the positioning fix"):
        est.predict(OdometrySample(0.02, 0.01, 0.0, 0.0, 0.0))


def test_dead_reckoning_follows_the_closed_form_arc():
    est = estimator("dead-reckoning", "odometry.preset=perfect")
    v, w, dt, n = 1.2, 0.4, 0.01, 500                  # 5 s on an arc of radius 3 m
    for k in range(n):
        est.predict(OdometrySample((k + 1) * dt, dt, v, 0.0, w))
    T, radius = n * dt, v / w
    x = START.x + radius * (math.sin(START.yaw + w * T) - math.sin(START.yaw))
    y = START.y - radius * (math.cos(START.yaw + w * T) - math.cos(START.yaw))
    s = est.state
    # the midpoint rule's chord errs by (ω·dt)²/24 of each step: 4e-6 m over the 6 m
    assert (s.x, s.y) == pytest.approx((x, y), abs=1e-5)
    assert s.yaw == pytest.approx(START.yaw + w * T, abs=1e-12)
    assert (s.speed, s.yaw_rate) == (v, w)


def test_dead_reckoning_uncertainty_grows_with_distance_and_time():
    est = estimator("dead-reckoning", "odometry.preset=optical-flow")
    sizes = []
    for k in range(300):
        est.predict(OdometrySample((k + 1) * 0.01, 0.01, 1.0, 0.0, 0.0))
        if k % 100 == 99:
            sizes.append(np.trace(est.covariance))
    assert sizes[0] < sizes[1] < sizes[2]
    P = est.covariance
    assert np.allclose(P, P.T) and np.all(np.linalg.eigvalsh(P) > 0)


# --------------------------------------------------------------------------- the correction

RES = 0.05


def sharp_map(walls) -> CertaintyGrid:
    """A 10 m × 10 m map whose ``walls`` (rows and columns of cells) hold 20 votes."""
    geometry = GridGeometry(0.0, 0.0, RES, 200, 200)
    config = Config()
    grid = CertaintyGrid(geometry, config.grid, Beam.from_config(config.sonar))
    grid.counts[:] = 0
    for kind, index in walls:
        if kind == "row":
            grid.counts[index, :] = 20
        else:
            grid.counts[:, index] = 20
    return grid


def window_readings(grid, track, pan_deg=range(-80, 81, 20)):
    """Exact returns from the true sensor poses of ``track`` [(x, y, yaw)]: for each,
    beams at the given angles from the yaw, ranged on the map itself."""
    beam = Beam.from_config(Config().sonar)
    out = []
    for x, y, yaw in track:
        for deg in pan_deg:
            h = yaw + math.radians(deg)
            rho, *_ = predicted_range(grid.counts, grid._grid_params, x, y, math.cos(h),
                                        math.sin(h), beam._shape.tan_a,
                                        beam.max_half_width_m, 5.5, 14)
            if rho > 0:
                out.append((x, y, h, rho))
    return out


PRIOR_SIGMA = (0.2, 0.2, math.radians(5))      # m, m, rad: the dead-reckoned estimate's


def corrected(grid, track, error, prior_sigma=PRIOR_SIGMA, match_yaw=True):
    """Fly the estimator's window with the pose ``error`` (dx, dy, dθ) applied to the
    estimate, about the last true position; returns the estimator after its match."""
    est = estimator("nn-correction", "localization.match_every=1000",
                    "localization.window=200", f"localization.match_yaw={match_yaw}")
    cx, cy, cyaw = track[-1]
    ex, ey, eth = error
    ct, st = math.cos(eth), math.sin(eth)
    est.mean[:] = [cx + ex, cy + ey, cyaw + eth, 0.0, 1.0]
    est.P = np.diag([prior_sigma[0] ** 2, prior_sigma[1] ** 2, prior_sigma[2] ** 2, 1e-10, 1e-10])
    readings = []
    for x, y, h, r in window_readings(grid, track):
        px = cx + ex + ct * (x - cx) - st * (y - cy)
        py = cy + ey + st * (x - cx) + ct * (y - cy)
        readings.append(Reading(0.0, "pan", px, py, h + eth, r))
    est.correct(readings, grid)
    est._match(grid)
    return est


TRACK = [(3.0 + 0.4 * k, 3.0 + 0.1 * k, math.radians(40)) for k in range(6)]


def test_a_corner_fixes_x_y_and_yaw():
    grid = sharp_map([("row", 140), ("col", 150)])       # walls at y = 7 m and x = 7.5 m
    error = (0.06, -0.05, math.radians(1.0))          # what a few seconds of drift make
    est = corrected(grid, TRACK, error)
    x, y, yaw = TRACK[-1]
    assert est.state.x == pytest.approx(x, abs=0.02)
    assert est.state.y == pytest.approx(y, abs=0.02)
    # the map gives ranges to cell centres (5 cm): over this 2 m track the yaw is fixed
    # to a few tenths of a degree (from 2°)
    assert est.state.yaw == pytest.approx(yaw, abs=math.radians(0.5))
    assert np.all(np.diag(est.covariance) < np.array([0.2, 0.2, math.radians(5)]) ** 2 / 4)


def test_without_the_lever_term_a_match_fixes_the_position_not_the_yaw():
    grid = sharp_map([("row", 140), ("col", 150)])
    est = corrected(grid, TRACK, (0.06, -0.05, 0.0), match_yaw=False)
    x, y, yaw = TRACK[-1]
    assert (est.state.x, est.state.y) == pytest.approx((x, y), abs=0.02)
    assert est.state.yaw == pytest.approx(yaw, abs=1e-9)          # no yaw information
    assert est.covariance[2, 2] == pytest.approx(PRIOR_SIGMA[2] ** 2, rel=1e-6)


def test_a_single_wall_fixes_its_normal_only():
    grid = sharp_map([("row", 140)])                     # one wall, y = 7 m: normal y
    error = (0.15, -0.10, 0.0)
    est = corrected(grid, TRACK, error, prior_sigma=(0.2, 0.2, math.radians(0.01)))
    x, y, _ = TRACK[-1]
    assert est.state.y == pytest.approx(y, abs=0.02)              # corrected
    assert est.state.x == pytest.approx(x + 0.15, abs=1e-6)       # not invented
    assert est.covariance[0, 0] == pytest.approx(0.2 ** 2, rel=1e-3)   # x unchanged
    assert est.covariance[1, 1] < 0.02 ** 2


def test_a_corridor_leaves_its_axis_free():
    grid = sharp_map([("row", 40), ("row", 140)])        # walls at y = 2 m and y = 7 m
    track = [(2.0 + 0.4 * k, 4.5, math.radians(10 * (k % 3) - 10)) for k in range(8)]
    error = (0.2, 0.1, math.radians(1.5))
    est = corrected(grid, track, error)
    x, y, yaw = track[-1]
    assert est.state.y == pytest.approx(y, abs=0.02)
    assert est.state.yaw == pytest.approx(yaw, abs=math.radians(0.5))
    assert est.state.x == pytest.approx(x + 0.2, abs=0.01)         # along the axis: free
    assert est.covariance[0, 0] > 0.9 * 0.2 ** 2


def test_no_match_without_enough_sharp_cells():
    grid = sharp_map([])
    est = corrected(grid, TRACK, (0.1, 0.1, 0.0))
    assert est.matches == 0 and est.state.x == pytest.approx(TRACK[-1][0] + 0.1)


def test_closing_on_a_mapped_wall_learns_the_flow_scale():
    """Flying at a wall already mapped, the ranges shrink by the true distance flown while
    a flow sensor reading 5 % high says 5 % more: the matches pull the estimate back, and
    through the filter's correlations the correction k of the flow's scale (velocity =
    k × flow) is learned: 1 / 1.05."""
    grid = sharp_map([("col", 150)])                     # a wall at x = 7.5 m
    beam = Beam.from_config(Config().sonar)
    est = estimator("nn-correction", "odometry.preset=custom",
                    "odometry.scale_error_frac=0.1", "odometry.velocity_noise_frac=0.01",
                    "odometry.velocity_noise_floor_mps=0.01", "odometry.gyro_bias_deg_s=0",
                    "odometry.gyro_noise_deg_s=0", "odometry.gyro_walk_deg_s_sqrt_s=0",
                    "localization.match_every=4", "localization.window=20")
    start = VehicleState(2.0, 5.0, 0.0, 1.0, 1.0)
    est.reset(np.random.default_rng(0), start)
    dt, speed, scale = 0.01, 1.0, 1.05
    for k in range(1, 401):                              # 4 s: 4 m flown, 4.2 m counted
        est.predict(OdometrySample(k * dt, dt, scale * speed, 0.0, 0.0))
        if k % 5:
            continue
        x_true, seen = start.x + speed * k * dt, est.state
        bearing = math.radians(30.0 * math.sin(k * dt * math.pi))      # the pan's sweep
        readings = []
        for sonar, b in (("forward", 0.0), ("pan", bearing)):
            rho, *_ = predicted_range(grid.counts, grid._grid_params, x_true, 5.0,
                                        math.cos(b), math.sin(b), beam._shape.tan_a,
                                        beam.max_half_width_m, 5.5, 14)
            if rho > 0:
                readings.append(Reading(k * dt, sonar, seen.x, seen.y, seen.yaw + b, rho))
        est.correct(readings, grid)
    assert est.matches > 10
    assert est.state.x == pytest.approx(start.x + 4.0, abs=0.05)   # dead reckoning: 4.2
    assert est.mean[4] == pytest.approx(1.0 / scale, abs=0.01)


# --------------------------------------------------------------------------- particle filter

def test_systematic_resampling_draws_at_the_cumulative_weights():
    from sonarnav.localization.pf_kernels import resample

    rng = np.random.default_rng(4)
    particles = rng.standard_normal((50, 5))
    w = rng.random(50) ** 4
    w /= w.sum()
    u0 = 0.37 / 50
    picks = np.searchsorted(np.cumsum(w), u0 + np.arange(50) / 50)   # the textbook rule
    assert np.array_equal(resample(particles, w, u0), particles[np.minimum(picks, 49)])


def test_moments_are_the_weighted_mean_and_covariance_the_yaw_circular():
    from sonarnav.localization.pf_kernels import moments

    rng = np.random.default_rng(5)
    particles = rng.standard_normal((40, 5))
    particles[:, 2] = math.pi - 0.2 * rng.random(40) * np.where(np.arange(40) % 2, -1, 1)
    particles[:, 2] = (particles[:, 2] + math.pi) % (2 * math.pi) - math.pi   # across ±π
    w = rng.random(40)
    w /= w.sum()
    mean, cov = moments(particles, w)
    assert mean[[0, 1, 3, 4]] == pytest.approx(w @ particles[:, [0, 1, 3, 4]], abs=1e-12)
    yaw = math.atan2(w @ np.sin(particles[:, 2]), w @ np.cos(particles[:, 2]))
    assert mean[2] == pytest.approx(yaw, abs=1e-12) and abs(mean[2]) > 3.0
    d = particles[:, :3] - mean[:3]
    d[:, 2] = (d[:, 2] + math.pi) % (2 * math.pi) - math.pi
    assert cov == pytest.approx((w[:, None] * d).T @ d, abs=1e-12)
    assert cov[2, 2] < 0.2 ** 2                  # not the spread of ±π taken literally


def test_an_unexplained_return_costs_every_particle_the_gate():
    from sonarnav.localization.pf_kernels import weigh

    grid, beam = sharp_map([]), Beam.from_config(Config().sonar)
    log_w = np.zeros(3)
    xs = np.full((1, 3), 5.0)
    weigh(grid.counts, grid._grid_params, xs, xs, np.zeros((1, 3)), np.array([2.0]),
          beam._shape.tan_a, beam.max_half_width_m, 0.3, 0.05, 0.01, 14, log_w)
    assert log_w == pytest.approx(np.full(3, -0.5 * (0.3 / 0.05) ** 2))


def test_the_particle_on_the_true_pose_weighs_most():
    from sonarnav.localization.pf_kernels import weigh

    grid = sharp_map([("row", 140), ("col", 150)])
    beam = Beam.from_config(Config().sonar)
    returns = window_readings(grid, TRACK[-1:], pan_deg=range(-80, 81, 10))
    offsets = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, -0.1, 0.0), (0.0, 0.0, 0.05)]
    xs = np.array([[x + dx for dx, _, _ in offsets] for x, _, _, _ in returns])
    ys = np.array([[y + dy for _, dy, _ in offsets] for _, y, _, _ in returns])
    hs = np.array([[h + dh for _, _, dh in offsets] for _, _, h, _ in returns])
    log_w = np.zeros(len(offsets))
    weigh(grid.counts, grid._grid_params, xs, ys, hs, np.array([r[3] for r in returns]),
          beam._shape.tan_a, beam.max_half_width_m, 0.3, 0.05, 0.01, 14, log_w)
    assert log_w[0] == pytest.approx(0.0, abs=1e-9)         # every range explained exactly
    assert np.all(log_w[1:] < -1.0)


def test_the_particle_filter_without_noise_dead_reckons_the_arc():
    pf = estimator("particle-filter", "odometry.preset=perfect", "localization.particles=20")
    dr = estimator("dead-reckoning", "odometry.preset=perfect")
    for k in range(300):
        for est in (pf, dr):
            est.predict(OdometrySample((k + 1) * 0.01, 0.01, 1.2, 0.1, 0.4))
    # the particles start spread by the take-off pose's σ (1 mm, 0.01°): over the 3.6 m
    # arc that is at most 2 mm between their mean and the one dead-reckoned pose
    assert (pf.state.x, pf.state.y) == pytest.approx((dr.state.x, dr.state.y), abs=2e-3)
    assert pf.state.yaw == pytest.approx(dr.state.yaw, abs=math.radians(0.01))
    assert pf.state.yaw != dr.state.yaw


def test_the_particle_filter_closing_on_a_mapped_wall_keeps_the_true_range():
    """As the nearest-neighbour correction above: a flow reading 5 % high, a wall
    already mapped; the particles whose scale is right survive."""
    grid = sharp_map([("col", 150)])
    beam = Beam.from_config(Config().sonar)
    overrides = ("odometry.preset=custom", "odometry.scale_error_frac=0.1",
                 "odometry.velocity_noise_frac=0.01", "odometry.velocity_noise_floor_mps=0.01",
                 "odometry.gyro_bias_deg_s=0", "odometry.gyro_noise_deg_s=0",
                 "odometry.gyro_walk_deg_s_sqrt_s=0", "localization.pf_every=2")
    results = []
    for method in ("particle-filter", "dead-reckoning"):
        est = estimator(method, *overrides)
        start = VehicleState(2.0, 5.0, 0.0, 1.0, 1.0)
        est.reset(np.random.default_rng(0), start)
        for k in range(1, 401):
            est.predict(OdometrySample(k * 0.01, 0.01, 1.05, 0.0, 0.0))
            if k % 5 == 0:
                seen, x_true = est.state, start.x + 0.01 * k
                rho, *_ = predicted_range(grid.counts, grid._grid_params, x_true, 5.0,
                                            1.0, 0.0, beam._shape.tan_a,
                                            beam.max_half_width_m, 5.5, 14)
                est.correct([Reading(k * 0.01, "forward", seen.x, seen.y, seen.yaw, rho)],
                            grid)
        results.append(est.state.x)
    assert results[0] == pytest.approx(6.0, abs=0.05)
    assert results[1] == pytest.approx(6.2, abs=0.02)          # dead reckoning: 5 % long


def test_on_the_true_pose_the_matches_ask_for_no_correction():
    """Flying on the truth, a shadow nn-correction sees the same readings and the map
    built on them, its estimate set to the true pose before each match: the corrections it
    would apply average zero along and across the track. (Predicting a return's range by
    its surface's nearest sharp cell — the near edge of the one-cell band the grid votes
    — asked for 15 mm backwards a match, seven standard errors; here the standard error
    is about 2 mm.)"""
    from sonarnav import load_world, make_planner
    from sonarnav.localization.nn_correction import NearestNeighbourCorrection
    from sonarnav.sim.simulator import Simulator

    config = Config().with_overrides(["sim.time_limit_s=30"])
    deltas = []

    class Shadow(NearestNeighbourCorrection):
        def _apply(self, delta, cx, cy):
            deltas.append((self.mean[2], *delta[:2]))

    sim = Simulator(load_world("course-b"), make_planner("vfh-star", config), config)
    fly = sim.autopilot.on_measurements
    shadow = Shadow(config.with_overrides(["localization.method=nn-correction"]))

    def on_measurements(measurements, t):
        readings, used = fly(measurements, t)
        shadow.mean[:3] = [sim.state.x, sim.state.y, sim.state.yaw]
        shadow.P = np.diag([0.05 ** 2, 0.05 ** 2, math.radians(1) ** 2, 1e-8, 1e-6])
        shadow.correct(used, sim.autopilot.grid)
        return readings, used

    sim.autopilot.on_measurements = on_measurements
    for seed in range(3):
        sim.reset(np.random.default_rng(seed))
        shadow.reset(np.random.default_rng(0), sim.state)
        while sim.step() is None:
            pass
    yaw, dx, dy = np.array(deltas).T
    along, across = np.cos(yaw) * dx + np.sin(yaw) * dy, -np.sin(yaw) * dx + np.cos(yaw) * dy
    n = len(deltas)
    assert n > 100
    assert abs(along.mean()) < 3.0 * along.std() / math.sqrt(n)     # 0.8 mm, SE 1.7 mm
    assert abs(across.mean()) < 0.01                               # 5 mm, SE 1.6 mm
