"""``sonarnav.detmath`` against 300-bit mpmath, C99's special values, and itself compiled
and uncompiled.

Each function must give the correctly rounded double on (nearly) every argument and stay
within 0.51 ulp on all of them; a wrong coefficient, constant or reduction step is off by
thousands of ulp.
"""

import math
import os
import subprocess
import sys
from fractions import Fraction

import mpmath
import numpy as np
import pytest

from sonarnav import detmath

mpmath.mp.prec = 300
N = 1500          # arguments per function and range


def ulp_error(got: float, true) -> float:
    """|got − true| in units in the last place of the double nearest ``true``."""
    nearest = float(true)
    if nearest == 0.0:
        return 0.0 if got == 0.0 else math.inf
    return float(abs(mpmath.mpf(got) - true) / mpmath.mpf(math.ulp(nearest)))


def check(function, exact, arguments) -> None:
    """Every result within 0.51 ulp; at most one in 500 not the correctly rounded one."""
    errors, wrong = [], 0
    for args in arguments:
        true = exact(*[mpmath.mpf(float(a)) for a in args])
        got = function(*[float(a) for a in args])
        errors.append(ulp_error(got, true))
        wrong += got != float(true)
    assert max(errors) <= 0.51, (function.__name__, max(errors))
    assert wrong <= len(arguments) // 500, (function.__name__, wrong, len(arguments))


rng = np.random.default_rng(20261222)


def single(values):
    return [(v,) for v in values]


@pytest.mark.parametrize(("function", "exact", "low", "high"), [
    (detmath.sin, mpmath.sin, -7.0, 7.0),
    (detmath.cos, mpmath.cos, -7.0, 7.0),
    (detmath.sin, mpmath.sin, -1e-3, 1e-3),
    (detmath.cos, mpmath.cos, 1.5, 1.6),             # cos near π/2: cancellation
    (detmath.sin, mpmath.sin, -7e5, 7e5),
    (detmath.tan, mpmath.tan, -1.5, 1.5),
    (detmath.atan, mpmath.atan, -3.0, 3.0),
    (detmath.asin, mpmath.asin, -1.0, 1.0),
    (detmath.asin, mpmath.asin, 0.999, 1.0),
    (detmath.exp, mpmath.exp, -30.0, 30.0),
    (detmath.exp, mpmath.exp, -708.0, 709.0),
])
def test_function_is_correctly_rounded(function, exact, low, high):
    check(function, exact, single(rng.uniform(low, high, N)))


def test_atan_of_large_and_tiny_arguments():
    values = np.concatenate([rng.standard_cauchy(N), 10.0 ** rng.uniform(-300, 300, N)])
    check(detmath.atan, mpmath.atan, single(values))


def test_atan2_in_every_quadrant_and_scale():
    y = rng.normal(size=N) * 10.0 ** rng.integers(-5, 6, N)
    x = rng.normal(size=N) * 10.0 ** rng.integers(-5, 6, N)
    check(detmath.atan2, mpmath.atan2, list(zip(y, x, strict=True)))


def test_hypot_over_many_scales():
    x = rng.normal(size=N) * 10.0 ** rng.integers(-300, 300, N)
    y = rng.normal(size=N) * 10.0 ** rng.integers(-3, 3, N) * np.abs(x)
    check(detmath.hypot, lambda a, b: mpmath.sqrt(a * a + b * b),
          list(zip(x, y, strict=True)))


def test_exp_with_subnormal_results_within_one_ulp():
    for x in rng.uniform(-745.0, -708.5, 300):
        assert ulp_error(detmath.exp(float(x)), mpmath.exp(mpmath.mpf(float(x)))) <= 1.0


def test_powi_by_whole_powers():
    arguments = [(float(b), int(n)) for b, n in zip(rng.uniform(0.1, 2.0, 300),
                                                    rng.integers(0, 40, 300), strict=True)]
    for b, n in arguments:
        assert ulp_error(detmath.powi(b, n), mpmath.mpf(b) ** n) <= 0.51
    assert detmath.powi(0.8, 0) == 1.0
    assert detmath.powi(3.0, 4) == 81.0
    with pytest.raises(ValueError):
        detmath.powi(2.0, -1)


def test_exact_values():
    assert detmath.sin(0.0) == 0.0 and math.copysign(1.0, detmath.sin(-0.0)) < 0
    assert detmath.cos(0.0) == 1.0
    assert detmath.exp(0.0) == 1.0 and detmath.exp(1.0) == math.e
    assert detmath.atan(1.0) == math.pi / 4
    assert detmath.atan2(1.0, 1.0) == math.pi / 4
    assert detmath.asin(1.0) == math.pi / 2 and detmath.asin(-1.0) == -math.pi / 2
    assert detmath.hypot(3.0, 4.0) == 5.0
    assert detmath.sin(math.pi / 6) == 0.49999999999999994     # the double below ½


@pytest.mark.parametrize(("y", "x", "expected"), [
    (0.0, 0.0, 0.0), (-0.0, 0.0, -0.0), (0.0, -0.0, math.pi), (-0.0, -0.0, -math.pi),
    (0.0, -1.0, math.pi), (-0.0, -1.0, -math.pi), (1.0, 0.0, math.pi / 2),
    (-1.0, -0.0, -math.pi / 2), (math.inf, math.inf, math.pi / 4),
    (math.inf, -math.inf, 3 * math.pi / 4), (-math.inf, 5.0, -math.pi / 2),
    (5.0, math.inf, 0.0), (5.0, -math.inf, math.pi), (-5.0, -math.inf, -math.pi),
])
def test_atan2_special_values_as_c99(y, x, expected):
    got = detmath.atan2(y, x)
    assert got == expected and math.copysign(1.0, got) == math.copysign(1.0, expected)
    assert got == math.atan2(y, x)


def test_non_finite_arguments():
    for f in (detmath.sin, detmath.cos, detmath.tan):
        assert math.isnan(f(math.inf)) and math.isnan(f(math.nan))
    assert detmath.exp(math.inf) == math.inf and detmath.exp(-math.inf) == 0.0
    assert detmath.exp(710.0) == math.inf and detmath.exp(-746.0) == 0.0
    assert math.isnan(detmath.exp(math.nan))
    assert detmath.atan(math.inf) == math.pi / 2 and detmath.atan(-math.inf) == -math.pi / 2
    assert math.isnan(detmath.asin(1.0000000000000002)) and math.isnan(detmath.asin(math.nan))
    assert detmath.hypot(math.inf, math.nan) == math.inf
    assert math.isnan(detmath.hypot(1.0, math.nan))
    assert math.isnan(detmath.atan2(math.nan, 1.0))


def test_constants_hold_their_values():
    pi = mpmath.pi
    assert abs(mpmath.mpf(detmath.PIO2_1) + detmath.PIO2_2 + detmath.PIO2_3 - pi / 2) < 2.0**-120
    assert mpmath.mpf(detmath.PI) + detmath.PI_LO - pi < 2.0**-105
    for c, hi, lo in zip((0.25, 0.5, 0.75, 1.0), detmath.ATAN_C_HI, detmath.ATAN_C_LO,
                         strict=True):
        assert abs(mpmath.mpf(hi) + lo - mpmath.atan(c)) < 2.0**-105
    assert abs(mpmath.mpf(detmath.LN2_HI) + detmath.LN2_LO - mpmath.log(2)) < 2.0**-85
    for value, bits in ((detmath.PIO2_1, 33), (detmath.PIO2_2, 33), (detmath.LN2_HI, 32)):
        assert Fraction(value).numerator.bit_length() <= bits    # so k·value is exact


def test_error_free_transformations_are_exact():
    a = rng.normal(size=2000) * 10.0 ** rng.integers(-20, 20, 2000)
    b = rng.normal(size=2000) * 10.0 ** rng.integers(-20, 20, 2000)
    for x, y in zip(a.tolist(), b.tolist(), strict=True):
        p, e = detmath.two_prod(x, y)
        assert Fraction(p) + Fraction(e) == Fraction(x) * Fraction(y)
        assert detmath._product_error_dekker(x, y, p) == e       # the uncompiled route
        s, f = detmath.two_sum(x, y)
        assert Fraction(s) + Fraction(f) == Fraction(x) + Fraction(y)


def test_array_forms_match_the_scalars_and_keep_shape():
    x = rng.uniform(-4, 4, (3, 5))
    assert detmath.sin_array(x).shape == (3, 5)
    assert all(detmath.sin_array(x).ravel() == [detmath.sin(v) for v in x.ravel()])
    assert all(detmath.cos_array(x).ravel() == [detmath.cos(v) for v in x.ravel()])
    assert all(detmath.exp_array(x).ravel() == [detmath.exp(v) for v in x.ravel()])
    u = np.clip(x / 4, -1, 1)
    assert all(detmath.asin_array(u).ravel() == [detmath.asin(v) for v in u.ravel()])
    assert detmath.atan2_array(x, 1.5).shape == (3, 5)
    assert all(detmath.atan2_array(x, 1.5).ravel() == [detmath.atan2(v, 1.5) for v in x.ravel()])
    assert detmath.hypot_array(3.0, 4.0).shape == () and float(detmath.hypot_array(3.0, 4.0)) == 5.0


DIGEST = """
import hashlib, numpy as np
from sonarnav import detmath as d
rng = np.random.default_rng(7)
x = rng.uniform(-10, 10, 4000); u = rng.uniform(-1, 1, 4000); y = rng.normal(size=4000)
h = hashlib.sha256()
for a in (d.sin_array(x), d.cos_array(x), d.exp_array(x), d.asin_array(u),
          d.atan2_array(y, x), d.hypot_array(y, x),
          np.array([d.tan(v) for v in u]), np.array([d.atan(v) for v in x]),
          np.array([d.powi(v, 7) for v in u])):
    h.update(a.tobytes())
print(h.hexdigest())
"""


def digest_in_subprocess(env_extra: dict[str, str]) -> str:
    env = {**os.environ, **env_extra}
    out = subprocess.run([sys.executable, "-c", DIGEST], env=env, capture_output=True,
                         text=True, check=True)
    return out.stdout.strip()


def test_compiled_and_plain_python_give_the_same_bits(tmp_path):
    compiled = digest_in_subprocess({"NUMBA_CACHE_DIR": str(tmp_path / "cache")})
    assert digest_in_subprocess({"NUMBA_DISABLE_JIT": "1"}) == compiled
