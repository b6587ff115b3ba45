"""Beam geometry, nearest echo, noise model and mounts (thesis §2.2, §3.1)."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sonarnav.config import SonarConfig
from sonarnav.geometry import GridGeometry, Pose
from sonarnav.sensing.array import SonarArray, noisy_range
from sonarnav.sensing.sonar import Beam, nearest_echo
from sonarnav.types import Measurement
from sonarnav.world import World

BEAM = Beam.from_config(SonarConfig())
TAN30 = math.tan(math.radians(30))
EXACT = SonarConfig(noise_frac=0.0, p_miss=0.0, p_spurious=0.0)


def wall_x(d, spacing=0.05, y_lo=-8.0, y_hi=8.0):
    """Points of a wall along the line x = d (m)."""
    y = np.arange(round((y_hi - y_lo) / spacing) + 1) * spacing + y_lo
    return np.column_stack([np.full_like(y, d), y])


class FakeWorld:
    def __init__(self, points):
        self.surface = cKDTree(points)


def side_wall_world(face_y=0.30):
    """10 m x 4 m at 0.05 m (x ∈ [-5, 5], y ∈ [-2, 2]) with a wall along all x filling
    y ∈ [face_y, face_y + 0.5] (``face_y`` a multiple of 0.05 m)."""
    geometry = GridGeometry(-5.0, -2.0, 0.05, 200, 80)
    occupied = np.zeros(geometry.shape, dtype=bool)
    row = round((face_y + 2.0) / 0.05)
    occupied[row:row + 10, :] = True
    return World(occupied, geometry, name="side-wall")


# --- beam geometry -----------------------------------------------------------------

def test_beam_width_at_one_two_and_ten_feet():
    assert 2 * BEAM.half_width(0.3048) == pytest.approx(2 * TAN30 * 0.3048, abs=1e-12)
    assert 2 * BEAM.half_width(0.3048) == pytest.approx(0.351953, abs=1e-6)
    assert 2 * BEAM.half_width(0.6096) == pytest.approx(0.6096)
    assert 2 * BEAM.half_width(3.048) == pytest.approx(0.6096)
    assert BEAM.half_width(-1.0) == 0.0
    np.testing.assert_allclose(BEAM.half_width(np.array([0.0, 0.3048, 3.048])),
                               [0.0, 0.3048 * TAN30, 0.3048])


def test_beam_from_config_uses_thesis_values():
    assert BEAM.half_angle == pytest.approx(math.radians(30))
    assert (BEAM.min_range_m, BEAM.max_range_m, BEAM.max_width_m) == (0.1524, 6.096, 0.6096)


def test_contains_edges_and_rotation():
    # heading 90°: forward is +y, lateral is -x
    dx = np.array([0.0, 0.30, 0.31, 0.0, 0.17, 0.18, 0.0, 0.3])
    dy = np.array([2.0, 2.0, 2.0, -2.0, 0.3, 0.3, 6.2, 6.09])
    mask, rho = BEAM.contains(dx, dy, math.pi / 2)
    # straight ahead; inside / outside the 2 ft part; behind; inside / outside the cone
    # (half-width at 0.3 m is 0.1732 m); beyond max range; corner with rho > 6.096 m
    assert mask.tolist() == [True, True, False, False, True, False, False, False]
    np.testing.assert_allclose(rho, np.hypot(dx, dy))
    assert BEAM.contains(0.0, 6.2, math.pi / 2, max_range=7.0)[0]


def test_beam_rejects_bad_parameters():
    with pytest.raises(ValueError, match="half_angle"):
        Beam(0.0, 0.6, 0.15, 6.0)
    with pytest.raises(ValueError, match="ranges"):
        Beam(0.5, 0.6, 1.0, 0.5)


# --- nearest echo ------------------------------------------------------------------

def test_nearest_echo_wall_straight_ahead():
    points = wall_x(3.0)
    assert nearest_echo(points, 0.0, 0.0, 0.0, BEAM) == pytest.approx(3.0)
    assert nearest_echo(cKDTree(points), 0.0, 0.0, 0.0, BEAM) == pytest.approx(3.0)
    # from (1, 0.5) facing the wall: 2 m
    assert nearest_echo(cKDTree(points), 1.0, 0.5, 0.0, BEAM) == pytest.approx(2.0)


def test_nearest_echo_wall_at_incidence_in_constant_width_part():
    # Wall x = D = 2 seen at 30° from its normal: the foot of the perpendicular lies
    # 2·sin30° = 1 m off the axis, outside the 0.3048 m half-width, so the nearest echo
    # is on the beam's edge l = -w: x = f·cos30° + w·sin30° = D gives
    # f = (2 − 0.1524)/0.8660254 = 2.133425, rho = hypot(f, w) = 2.155088 m.
    points = wall_x(2.0, spacing=0.001)
    expected = math.hypot((2.0 - 0.3048 * 0.5) / math.cos(math.radians(30)), 0.3048)
    assert expected == pytest.approx(2.155088, abs=1e-6)
    got = nearest_echo(cKDTree(points), 0.0, 0.0, math.radians(30), BEAM)
    assert got == pytest.approx(expected, abs=1e-3)
    assert got > 2.0 + 0.1  # clearly not the perpendicular distance


def test_nearest_echo_wall_at_incidence_in_cone_part():
    # Wall x = 0.3 seen at 45°: the cone edge at 45° − 30° = 15° hits it first,
    # at rho = 0.3 / cos15° = 0.310583 m (forward distance 0.269 m, inside the cone).
    points = wall_x(0.3, spacing=0.0005, y_lo=-1.0, y_hi=1.0)
    got = nearest_echo(points, 0.0, 0.0, math.radians(45), BEAM)
    assert got == pytest.approx(0.3 / math.cos(math.radians(15)), abs=5e-4)


def test_nearest_echo_just_inside_and_just_outside_the_edge():
    inside = np.array([[2.0, 0.30], [4.0, -3.0]])
    outside = np.array([[2.0, 0.31], [4.0, -3.0]])
    assert nearest_echo(inside, 0.0, 0.0, 0.0, BEAM) == pytest.approx(math.hypot(2.0, 0.3))
    assert nearest_echo(outside, 0.0, 0.0, 0.0, BEAM) == math.inf


def test_nearest_echo_out_of_range_and_empty():
    assert nearest_echo(np.array([[6.2, 0.0]]), 0.0, 0.0, 0.0, BEAM) == math.inf
    assert nearest_echo(np.array([[6.0, 0.0]]), 0.0, 0.0, 0.0, BEAM) == pytest.approx(6.0)
    assert nearest_echo(cKDTree(np.array([[-3.0, 0.0]])), 0.0, 0.0, 0.0, BEAM) == math.inf
    assert nearest_echo(np.empty((0, 2)), 0.0, 0.0, 0.0, BEAM) == math.inf


def test_nearest_echo_tree_equals_points():
    rng = np.random.default_rng(3)
    points = rng.uniform(-8, 8, size=(3000, 2))
    tree = cKDTree(points)
    for heading in np.linspace(-math.pi, math.pi, 17):
        assert nearest_echo(tree, 0.5, -0.2, heading, BEAM) == nearest_echo(
            points, 0.5, -0.2, heading, BEAM)


def test_nearest_echo_rejects_bad_points():
    with pytest.raises(ValueError, match="surface"):
        nearest_echo(np.zeros((4, 3)), 0.0, 0.0, 0.0, BEAM)


# --- nearest echo in a world of solid squares ----------------------------------------

def test_nearest_echo_sees_a_wall_face_inside_the_edge_of_the_beam():
    # A wall face 0.30 m to the side of a sensor heading +x: the beam's half-width is
    # 0.3048 m, so the face lies inside the beam from where the cone edge reaches it,
    # f = 0.30 / tan30° = 0.5196 m, at 0.30 / sin30° = 0.600 m. Cell centres (0.325 m
    # off the axis) never enter the beam: the old centre test returned inf.
    world = side_wall_world(0.30)
    assert world.clearance(0.0, 0.0) == pytest.approx(0.30)
    assert nearest_echo(world.surface, 0.0, 0.0, 0.0, BEAM) == pytest.approx(0.6, abs=1e-9)
    # the cell centres alone (the old model) miss it and see the east border at 5 m
    assert nearest_echo(world.obstacle_points, 0.0, 0.0, 0.0, BEAM) > 5.0
    # a face 0.35 m to the side lies outside the 0.3048 m beam (the east border at 5 m is
    # seen); at 0.25 m the cone edge meets it at 0.25 / sin30° = 0.5 m
    assert nearest_echo(side_wall_world(0.35).surface, 0.0, 0.0, 0.0,
                        BEAM) == pytest.approx(5.0, abs=1e-9)
    assert nearest_echo(side_wall_world(0.25).surface, 0.0, 0.0, 0.0,
                        BEAM) == pytest.approx(0.5, abs=1e-9)
    forward, _ = SonarArray(EXACT).measure(world, Pose(0.0, 0.0, 0.0), 0.5,
                                           np.random.default_rng(0))
    assert forward.range_m == pytest.approx(24 * 0.0254)   # 0.6 m = 23.6 in


def test_nearest_echo_is_the_distance_to_the_face_not_to_cell_centres():
    # a wall across the beam whose face is 2.0 m ahead: 2.0 m, not 2.025 m (the centres
    # of its cells); at 30° incidence the nearest point is on the beam's edge
    geometry = GridGeometry(-1.0, -3.0, 0.05, 100, 120)
    occupied = np.zeros(geometry.shape, dtype=bool)
    occupied[:, 60:64] = True                                    # x ∈ [2.0, 2.2]
    world = World(occupied, geometry)
    assert nearest_echo(world.surface, 0.0, 0.0, 0.0, BEAM) == pytest.approx(2.0, abs=1e-9)
    assert nearest_echo(world.obstacle_points, 0.0, 0.0, 0.0, BEAM) == pytest.approx(
        math.hypot(2.025, 0.025))                                # the centres: 2.5 cm long
    expected = math.hypot((2.0 - 0.3048 * 0.5) / math.cos(math.radians(30)), 0.3048)
    assert nearest_echo(world.surface, 0.0, 0.0, math.radians(30), BEAM) == pytest.approx(
        expected, abs=1e-9)


def test_a_sensor_in_or_on_an_obstacle_reads_zero():
    world = side_wall_world(0.30)
    surface = world.surface
    for heading in (0.0, math.pi / 2, -math.pi / 2, math.pi):
        assert nearest_echo(surface, 1.0, 0.45, heading, BEAM) == 0.0   # inside the wall
        assert nearest_echo(surface, 1.0, 0.30, heading, BEAM) == 0.0   # on its face
        assert nearest_echo(surface, 1.0, 0.30 - 1e-10, heading, BEAM) == 0.0  # 0.1 nm
        assert nearest_echo(surface, 7.0, 0.0, heading, BEAM) == 0.0    # outside the map
    # 1 µm below the face, heading away from it: the echo of the far side of the map
    assert nearest_echo(surface, 1.0, 0.30 - 1e-6, -math.pi / 2, BEAM) == pytest.approx(
        2.30 - 1e-6, abs=1e-9)
    reading = SonarArray(EXACT).measure(world, Pose(1.0, 0.45, 0.0), 0.5,
                                        np.random.default_rng(0))[0]
    assert reading.range_m == pytest.approx(0.1524)     # the echo at 0 m reads 6 in


# --- noise model -------------------------------------------------------------------

def test_quantisation_to_one_inch_and_clamping():
    rng = np.random.default_rng(0)
    assert noisy_range(1.0, EXACT, rng) == pytest.approx(39 * 0.0254)      # 39.37 in
    assert noisy_range(1.013, EXACT, rng) == pytest.approx(40 * 0.0254)    # 39.88 in
    assert noisy_range(0.05, EXACT, rng) == pytest.approx(0.1524)          # below 6 in
    assert noisy_range(6.3, EXACT, rng) == pytest.approx(6.096)            # above 20 ft
    assert math.isnan(noisy_range(math.inf, EXACT, rng))                   # no echo


def test_miss_and_spurious_probabilities():
    rng = np.random.default_rng(1)
    always_miss = dataclasses.replace(EXACT, p_miss=1.0)
    assert all(math.isnan(noisy_range(2.0, always_miss, rng)) for _ in range(50))
    always_spurious = dataclasses.replace(EXACT, p_spurious=1.0)
    values = np.array([noisy_range(r, always_spurious, rng)
                       for r in [2.0, math.inf] * 100])
    assert np.all((values >= 0.1524) & (values <= 6.096))
    np.testing.assert_allclose(values / 0.0254, np.rint(values / 0.0254), atol=1e-9)
    assert values.max() - values.min() > 4.0  # spread over the range, not the true 2 m


def test_gaussian_noise_is_one_percent_of_range():
    rng = np.random.default_rng(2)
    cfg = dataclasses.replace(EXACT, noise_frac=0.01)
    values = np.array([noisy_range(3.0, cfg, rng) for _ in range(4000)])
    assert values.mean() == pytest.approx(3.0, abs=0.003)
    assert values.std() == pytest.approx(0.03, rel=0.1)


def test_every_reading_takes_four_draws():
    for true_range in (2.0, math.inf):
        rng = np.random.default_rng(5)
        noisy_range(true_range, SonarConfig(), rng)
        reference = np.random.default_rng(5)
        reference.random(3)
        reference.standard_normal()
        assert rng.random() == reference.random()


def test_same_seed_same_readings_other_seed_different():
    world = FakeWorld(np.concatenate([wall_x(3.0), wall_x(-2.5)]))
    sonars = SonarArray(SonarConfig())
    pose = Pose(0.0, 0.0, 0.3)

    def run(seed):
        rng = np.random.default_rng(seed)
        return [r for k in range(30) for r in sonars.measure(world, pose, 0.049 * k, rng)]

    first = run(7)
    assert first == run(7)
    assert [r.range_m for r in first] != [r.range_m for r in run(8)]


# --- mounts ------------------------------------------------------------------------

def test_pan_angle_triangular_sweep():
    sonars = SonarArray(SonarConfig(pan_limit_deg=90, pan_rate_deg_s=180))
    assert sonars.sweep_s == pytest.approx(1.0)
    expected = {0.0: -90, 0.25: -45, 0.5: 0, 0.75: 45, 1.0: 90, 1.25: 45, 1.5: 0,
                2.0: -90, 2.25: -45}
    for t, deg in expected.items():
        assert sonars.pan_angle(t) == pytest.approx(math.radians(deg), abs=1e-12), t
    assert SonarArray(SonarConfig(pan_limit_deg=0)).pan_angle(0.3) == 0.0


def test_measure_forward_and_pan_in_the_body_frame():
    world = FakeWorld(wall_x(3.0))
    sonars = SonarArray(EXACT)
    rng = np.random.default_rng(0)
    forward, pan = sonars.measure(world, Pose(0.0, 0.0, 0.0), 0.5, rng)  # pan at 0°
    assert isinstance(forward, Measurement)
    assert (forward.sonar, pan.sonar) == ("forward", "pan")
    assert forward.range_m == pytest.approx(118 * 0.0254)   # 3.0 m = 118.1 in
    assert forward.bearing == 0.0 and pan.bearing == pytest.approx(0.0)
    forward, pan = sonars.measure(world, Pose(0.0, 0.0, 0.0), 0.0, rng)  # pan at -90°
    assert pan.bearing == pytest.approx(-math.pi / 2)
    assert math.isnan(pan.range_m)                         # nothing in range
    assert pan.t_s == 0.0 and not hasattr(pan, "x")        # no pose: the body frame


def test_a_measurement_is_placed_on_the_pose_it_is_given():
    m = Measurement(1.5, "pan", math.radians(60), 2.0)
    reading = m.placed(Pose(1.0, 2.0, math.radians(150)))
    assert (reading.t_s, reading.sonar, reading.x, reading.y, reading.range_m) == (
        1.5, "pan", 1.0, 2.0, 2.0)
    assert reading.heading == pytest.approx(math.radians(-150))     # 210° wrapped
    pose = Pose(0.0, 0.0, 0.3)
    forward = Measurement(0.0, "forward", 0.0, 1.0).placed(pose)
    assert forward.heading == pose.yaw                              # the yaw, bit for bit


def test_read_altitude_quantised_and_noisy():
    rng = np.random.default_rng(0)
    assert SonarArray(EXACT).read_altitude(1.0, rng) == pytest.approx(39 * 0.0254)
    assert SonarArray(EXACT).read_altitude(0.05, rng) == pytest.approx(0.1524)
    noisy = SonarArray(SonarConfig(noise_frac=0.05))
    values = {noisy.read_altitude(1.0, rng) for _ in range(50)}
    assert len(values) > 3
    assert SonarArray().period_s == 0.05
