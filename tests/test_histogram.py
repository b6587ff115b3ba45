"""Hand-computed answers for the polar-histogram steps (eq. 4.4–4.18, 4.21)."""

import math

import numpy as np
import pytest

from sonarnav.geometry import sector_delta
from sonarnav.planning.histogram import (
    ActiveWindow,
    binary_histogram,
    candidate_directions,
    cell_magnitudes,
    enlargement_angle,
    magnitude_constants,
    masked_histogram,
    openings,
    polar_density,
    primary_histogram,
    smoothed_density,
    turn_limits,
    turning_centres,
)

K = 72


@pytest.fixture(scope="module")
def table():
    # w_s = 33 cells of 0.15 m, r_obs = 0.45 m (so γ = 30° at d = 0.9 m)
    return ActiveWindow.build(33, K, 0.15, 0.45)


def test_delta_across_the_wrap():
    # eq. 4.21 with K = 72: 71 → 1 is two sectors across 0, not 70
    assert sector_delta(71, 1, K) == 2
    assert sector_delta(1, 71, K) == 2
    assert sector_delta(0.5, 71.5, K) == 1
    assert sector_delta(0, 36, K) == 36
    assert sector_delta(10, 70, K) == 12


def test_magnitude_constants_a_and_b():
    a, b = magnitude_constants(16)
    assert (a, b) == (257.0, 1.0)
    assert a - b * 16**2 == 1.0                    # eq. 4.4: a − b·d_max² = 1


def test_window_tables(table):
    half = 16
    # cell 3 east and 4 north of the vehicle: d = 5 cells = 0.75 m, β = atan2(4, 3)
    assert table.distance_cells[half + 4, half + 3] == 5
    assert table.distance_m[half + 4, half + 3] == pytest.approx(0.75)
    assert table.direction[half + 4, half + 3] == pytest.approx(math.atan2(4, 3))
    assert table.factor[half + 4, half + 3] == 257 - 25
    assert table.factor[half, half + 16] == 1.0    # d = d_max: exactly 1
    assert table.factor[0, 0] == 0.0               # corner beyond d_max
    assert table.factor[half, half] == 0.0         # the vehicle's own cell
    assert table.radius_m == pytest.approx(2.4)


def test_cell_magnitudes_use_only_cells_at_threshold(table):
    window = np.full((33, 33), 9, dtype=np.int16)  # all just below the threshold
    window[16 + 4, 16 + 3] = 10
    m = cell_magnitudes(window, 10, table)
    assert m[16 + 4, 16 + 3] == 100 * (257 - 25)   # c*² (a − b d²) = 23,200
    assert np.count_nonzero(m) == 1


def test_polar_density_bins_by_direction(table):
    m = np.zeros((33, 33))
    m[16 + 4, 16 + 3] = 23200.0                    # β = 53.13° → sector 11 (55°)
    m[16, 16 - 2] = 500.0                          # β = 180° → sector 36
    h = polar_density(m, table)
    assert h.shape == (K,)
    assert h[11] == 23200.0 and h[36] == 500.0 and h.sum() == 23700.0


def test_smoothing_by_hand_across_the_wrap():
    # l = 3: weights 1, 2, 3, 2, 1 over 2l + 1 = 7; spikes of 7 in sectors 71 and 0
    h = np.zeros(K)
    h[0] = h[71] = 7.0
    s = smoothed_density(h, 3)
    assert s[0] == pytest.approx((3 * 7 + 2 * 7) / 7)       # 5
    assert s[71] == pytest.approx(5.0)
    assert s[1] == pytest.approx((2 * 7 + 1 * 7) / 7)       # 3
    assert s[70] == pytest.approx(3.0)
    assert s[2] == pytest.approx(1.0) and s[69] == pytest.approx(1.0)
    assert s[3] == 0 and s[68] == 0
    assert s.sum() == pytest.approx(18.0)


def test_enlargement_angle_at_known_distance():
    assert enlargement_angle(0.84, 0.42) == pytest.approx(math.radians(30))  # arcsin ½
    assert enlargement_angle(0.42, 0.42) == pytest.approx(math.pi / 2)
    assert enlargement_angle(0.10, 0.42) == pytest.approx(math.pi / 2)       # clamped


def test_primary_histogram_covers_the_enlarged_span(table):
    # a cell 6 cells north: d = 0.9 m, γ = arcsin(0.45/0.9) = 30°, β = 90°
    # → sectors whose centre lies in [60°, 120°]: 12 … 24
    window = np.zeros((33, 33), dtype=np.int16)
    window[16 + 6, 16] = 10
    m = cell_magnitudes(window, 10, table)
    h = primary_histogram(m, table)
    expected = np.zeros(K)
    expected[12:25] = 100 * (257 - 36)             # 22,100 in each covered sector
    np.testing.assert_allclose(h, expected)


def test_binary_hysteresis_sequence():
    # eq. 4.13, τ_low = 5, τ_high = 10, one sector over six decisions
    sequence = [3.0, 7.0, 12.0, 7.0, 10.0, 4.0, 7.0]
    expected = [False, False, True, True, True, False, False]
    state = None
    got = []
    for value in sequence:
        state = binary_histogram(np.array([value]), 5.0, 10.0, state)
        got.append(bool(state[0]))
    assert got == expected


def test_turning_centres_in_the_map_frame():
    (rx, ry), (lx, ly) = turning_centres(0.0, 2.0)      # heading east
    assert (rx, ry) == pytest.approx((0.0, -2.0))       # right centre to the south
    assert (lx, ly) == pytest.approx((0.0, 2.0))        # left centre to the north
    (rx, ry), (lx, ly) = turning_centres(math.pi / 2, 1.0)  # heading north
    assert (rx, ry) == pytest.approx((1.0, 0.0)) and (lx, ly) == pytest.approx((-1.0, 0.0))


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_obstacle_in_one_turning_circle_masks_that_side_only(side):
    # heading east, r_t = 1 m, r_obs = 0.3 m; an obstacle at (0.5, ±1.0): it is 0.5 m from
    # the centre of the circle on its side (< r_t + r_obs = 1.3 m) and √(0.25 + 4) = 2.06 m
    # from the other centre (not < 1.3 m)
    left, right = turn_limits(np.array([0.5]), np.array([side]), 0.0, 1.0, 0.3)
    limit = math.atan2(1.0, 0.5)                        # 63.4°
    if side > 0:
        assert left == pytest.approx(limit) and right == pytest.approx(math.pi)
    else:
        assert right == pytest.approx(limit) and left == pytest.approx(math.pi)
    masked = masked_histogram(np.zeros(K, bool), 0.0, left, right)
    near, far = (12, 13) if side > 0 else (K - 12, K - 13)   # 60° and 65° on that side
    assert not masked[near] and masked[far]
    masked_side = np.flatnonzero(masked)
    other = np.arange(1, 36) if side < 0 else np.arange(37, 72)
    assert not np.any(np.isin(masked_side, other))     # the other side is untouched
    assert not masked[0] and not masked[36]            # ahead and behind stay reachable


def test_turn_test_is_squared():
    # r_t = 0.5 m, r_obs = 0.3 m; an obstacle 0.85 m north of the left centre (0, 0.5):
    # d_l² = 0.7225 is not < (r_t + r_obs)² = 0.64, so nothing is masked — the thesis's
    # unsquared form, d_l² < 0.8, would wrongly mask the left side
    left, right = turn_limits(np.array([0.0]), np.array([1.35]), 0.0, 0.5, 0.3)
    assert (left, right) == (math.pi, math.pi)
    assert not masked_histogram(np.zeros(K, bool), 0.0, left, right).any()
    # 0.75 m from the centre (d_l² = 0.5625 < 0.64) it is masked from 90° on
    left, _ = turn_limits(np.array([0.0]), np.array([1.25]), 0.0, 0.5, 0.3)
    assert left == pytest.approx(math.pi / 2)


def test_openings_wrap_around_sector_zero():
    free = np.zeros(K, bool)
    free[[70, 71, 0, 1]] = True
    free[10:41] = True
    assert sorted(openings(free)) == [(10, 31), (70, 4)]
    assert openings(np.ones(K, bool)) == [(0, K)]
    assert openings(np.zeros(K, bool)) == []


def test_candidates_from_a_narrow_and_a_wide_opening():
    free = np.zeros(K, bool)
    free[[70, 71, 0, 1]] = True                 # narrow (4 < 18), across 0: centre 71.5
    free[10:41] = True                          # wide (31): borders at 9.5 and 40.5
    got = candidate_directions(free, 20.0, 18)
    # c_r = 9.5 + 9 = 18.5, c_l = 40.5 − 9 = 31.5, target 20 inside the opening
    assert sorted(got) == [18.5, 20.0, 31.5, 71.5]
    # a target outside every opening gives no target candidate
    assert sorted(candidate_directions(free, 50.0, 18)) == [18.5, 31.5, 71.5]


def test_candidates_from_a_wide_opening_spanning_zero():
    free = np.zeros(K, bool)
    free[60:] = True
    free[:12] = True                            # sectors 60 … 71, 0 … 11: 24 wide
    got = candidate_directions(free, 2.0, 18)
    # borders 59.5 and 11.5: c_r = 68.5, c_l = 2.5; target 2 inside
    assert sorted(got) == [2.0, 2.5, 68.5]
    narrow = np.zeros(K, bool)
    narrow[[70, 71, 0]] = True
    assert candidate_directions(narrow, 30.0, 18) == [71.0]


def test_candidates_all_free_or_all_blocked():
    assert candidate_directions(np.ones(K, bool), 13.3, 18) == [13.3]
    assert candidate_directions(np.zeros(K, bool), 13.3, 18) == []


def test_opening_of_exactly_s_max_gives_its_centre_once():
    free = np.zeros(K, bool)
    free[10:28] = True                          # 18 sectors: 9.5 … 27.5
    assert candidate_directions(free, 50.0, 18) == [18.5]


def test_bad_window_parameters_raise():
    with pytest.raises(ValueError, match="odd"):
        ActiveWindow.build(32, K, 0.15, 0.4)
    with pytest.raises(ValueError, match="tau_low"):
        binary_histogram(np.zeros(3), 2.0, 1.0)
