"""Beam, noise and mount cases written from the mutation run's survivors (docs/mutation.md).

The noise cases draw from a seeded generator and compute the expected reading from the
same draws with the formulas of ``noisy_range``'s docstring; the pan angles come from
the triangular sweep at chosen times; the beam's edges from exactly representable
points.
"""

import dataclasses
import math
import re

import numpy as np
import pytest

from sonarnav.config import SonarConfig
from sonarnav.sensing.array import SonarArray, noisy_range
from sonarnav.sensing.sonar import Beam, nearest_echo

EXACT = SonarConfig(noise_frac=0.0, p_miss=0.0, p_spurious=0.0)
INCH = 0.0254


def draws(seed):
    """The four draws ``noisy_range`` takes: u_miss, u_spurious, u_uniform, z."""
    rng = np.random.default_rng(seed)
    u_miss, u_spurious, u_uniform = rng.random(3)
    return float(u_miss), float(u_spurious), float(u_uniform), float(rng.standard_normal())


def inches(r, config=EXACT):
    """Quantised to whole inches and clamped to the sensor's range."""
    return min(max(round(r / INCH) * INCH, config.min_range_m), config.max_range_m)


# --- Beam validation -------------------------------------------------------------------

@pytest.mark.parametrize("half_angle", [0.0, -0.1, math.pi / 2, 2.0, math.nan])
def test_beam_rejects_a_half_angle_outside_zero_to_a_right_angle(half_angle):
    message = f"Beam half_angle must be in (0, π/2) rad, got {half_angle!r}"
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        Beam(half_angle, 0.6, 0.15, 6.0)


@pytest.mark.parametrize("width", [0.0, -0.6, math.inf, math.nan])
def test_beam_rejects_a_bad_width(width):
    message = f"Beam max_width_m must be a positive number of metres, got {width!r}"
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        Beam(0.5, width, 0.15, 6.0)


@pytest.mark.parametrize("lo, hi", [(0.0, 6.0), (-0.1, 6.0), (2.0, 2.0), (3.0, 2.0),
                                    (0.15, math.inf), (0.15, math.nan)])
def test_beam_rejects_bad_ranges(lo, hi):
    message = (f"Beam ranges must satisfy 0 < min_range_m < max_range_m < inf, got "
               f"{lo!r} and {hi!r}")
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        Beam(0.5, 0.6, lo, hi)


def test_beam_accepts_wide_angles_and_close_ranges():
    wide = Beam(1.5, 0.6, 0.15, 6.0)        # 86°, beyond π/3
    assert wide.half_width(0.01) == pytest.approx(0.01 * math.tan(1.5))   # < 0.3 m
    assert Beam(0.5, 1e-6, 1e-9, 2e-9).max_half_width_m == 5e-7


# --- Beam edges (both closed) ------------------------------------------------------------

def test_contains_includes_the_lateral_edge_and_the_range_limit():
    beam = Beam.from_config(SonarConfig())
    half = beam.max_half_width_m            # 0.3048 m, exactly half of 0.6096
    dx = np.array([2.0, 2.0, 2.0, 6.096, 6.097])
    dy = np.array([half, -half, np.nextafter(half, 1.0), 0.0, 0.0])
    mask, rho = beam.contains(dx, dy, 0.0)
    assert mask.tolist() == [True, True, False, True, False]
    assert rho[3] == 6.096
    # with an explicit limit: a point exactly at it is in
    assert beam.contains(1.5, 0.0, 0.0, 1.5)[0]
    assert not beam.contains(np.nextafter(1.5, 2.0), 0.0, 0.0, 1.5)[0]


# --- noise ------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("true", [0.8, 2.5, 4.0])
def test_noisy_range_is_true_times_one_plus_noise(seed, true):
    config = dataclasses.replace(EXACT, noise_frac=0.1)
    *_, z = draws(seed)
    expected = inches(true * (1.0 + 0.1 * z), config)
    assert noisy_range(true, config, np.random.default_rng(seed)) == pytest.approx(expected)


def test_noisy_range_miss_and_spurious_thresholds_are_strict():
    seed = 4
    u_miss, u_spurious, u_uniform, z = draws(seed)
    read = inches(2.0 * (1.0 + 0.01 * z))
    spurious = inches(0.1524 + u_uniform * (6.096 - 0.1524))
    base = dataclasses.replace(EXACT, noise_frac=0.01)

    def run(**kw):
        return noisy_range(2.0, dataclasses.replace(base, **kw), np.random.default_rng(seed))

    # missed iff u_miss < p_miss
    assert run(p_miss=u_miss) == pytest.approx(read)
    assert math.isnan(run(p_miss=float(np.nextafter(u_miss, 1.0))))
    # spurious iff u_spurious < p_spurious, spanning [min_range, max_range]
    assert run(p_spurious=u_spurious) == pytest.approx(read)
    assert run(p_spurious=float(np.nextafter(u_spurious, 1.0))) == pytest.approx(spurious)
    assert spurious != pytest.approx(read)


@pytest.mark.parametrize("seed", [5, 6, 7, 8])
def test_spurious_returns_span_the_range(seed):
    _, _, u_uniform, _ = draws(seed)
    config = SonarConfig(min_range_m=0.5, max_range_m=5.5, p_spurious=1.0, p_miss=0.0)
    expected = inches(0.5 + u_uniform * 5.0, config)
    for true in (1.0, math.inf):
        got = noisy_range(true, config, np.random.default_rng(seed))
        assert got == pytest.approx(expected)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_read_altitude_is_altitude_times_one_plus_noise(seed):
    z = float(np.random.default_rng(seed).standard_normal())
    sonars = SonarArray(SonarConfig(noise_frac=0.1))
    expected = inches(3.0 * (1.0 + 0.1 * z))
    assert sonars.read_altitude(3.0, np.random.default_rng(seed)) == pytest.approx(expected)


# --- pan angle --------------------------------------------------------------------------

# ±60° at 40°/s: one sweep (−60° → +60°) takes 3 s, the full cycle 6 s.
@pytest.mark.parametrize("t, deg", [
    (0.0, -60), (0.75, -30), (1.5, 0), (2.25, 30), (3.0, 60), (3.75, 30), (4.5, 0),
    (6.0, -60), (6.75, -30), (12.75, -30),
    (-0.75, -30), (-1.5, 0), (-3.0, 60), (-3.75, 30), (-4.5, 0), (-6.0, -60),
    (-6.75, -30), (-7.5, 0),
    # times off the 0.75 s grid: phase 1/3 and 2/3 of a sweep
    (1.0, -20), (2.0, 20), (4.0, 20), (5.0, -20), (-1.0, -20), (-2.0, 20), (-5.0, -20),
])
def test_pan_angle_at_chosen_times_of_a_three_second_sweep(t, deg):
    sonars = SonarArray(SonarConfig(pan_limit_deg=60, pan_rate_deg_s=40))
    assert sonars.sweep_s == 3.0
    assert sonars.pan_angle(t) == pytest.approx(math.radians(deg), abs=1e-12)


# --- nearest_echo input -------------------------------------------------------------------

def test_nearest_echo_names_what_it_accepts():
    message = ("nearest_echo: surface must be a Surface, a cKDTree or an (N, 2) array of "
               "points, got an array of shape (4, 3)")
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        nearest_echo(np.zeros((4, 3)), 0.0, 0.0, 0.0, Beam.from_config(SonarConfig()))


def test_nearest_echo_beyond_range_at_the_beams_corner_and_exactly_at_it():
    beam = Beam.from_config(SonarConfig())       # 6.096 m, 0.3048 m half-width
    # within the beam's width but hypot(6.09, 0.30) = 6.0974 m > 6.096 m: no echo
    assert nearest_echo(np.array([[6.09, 0.30]]), 0.0, 0.0, 0.0, beam) == math.inf
    # exactly at the range limit (closed): echoes
    assert nearest_echo(np.array([[6.096, 0.0]]), 0.0, 0.0, 0.0, beam) == 6.096


def test_nearest_echo_searches_past_the_first_stretch_for_a_closer_point():
    # half-angle 0.8 rad, 0.4 m wide: the cone reaches full width at 0.2 / tan 0.8 =
    # 0.194 m, the first stretch searched. Both points are in the beam (|lateral| <=
    # 0.2 m); the nearer one, hypot(0.24, 0.18) = 0.3 m, found in the second stretch,
    # must win over hypot(0.28, 0.12) = 0.3046 m, found in the first.
    beam = Beam(0.8, 0.4, 0.05, 2.5)
    points = np.array([[0.28, -0.12], [0.24, 0.18]])
    assert beam.contains(points[:, 0], points[:, 1], 0.0)[0].all()
    assert nearest_echo(points, 0.0, 0.0, 0.0, beam) == pytest.approx(0.3)
