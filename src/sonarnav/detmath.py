"""Elementary functions that give the same bits on every CPU and operating system.

(Over 300 lines: the double-double arithmetic and seven functions built on it belong
together; each function is short.)

Why not ``math`` or NumPy
-------------------------
IEEE 754 fixes the result of +, −, ×, ÷ and √ to the bit, but not of sin, cos, atan2, exp
and their kind. The C library picks a variant per CPU at load time: glibc's x86-64
``sin``, ``cos``, ``atan``, ``atan2``, ``asin``, ``exp``, ``log`` and ``pow`` (Python's
``x ** y``, even ``x ** 2``) each have an FMA variant that a CPU without FMA does not run,
and the two disagree in the last bit for about one argument in a thousand
(``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA`` shows it on any machine); macOS and
Windows bring other libraries again. NumPy's ufuncs (``np.exp``, ``np.sin``,
``np.arctan2``, …) have AVX2 and AVX-512 kernels of their own, chosen the same way. A
flight amplifies one last-bit difference into a different path, so the simulator would
not repeat on another machine.

The functions here use only +, −, ×, ÷, √, ``floor``, the floating-point remainder,
``ldexp`` and ``copysign``, each of which IEEE 754 defines exactly, in the written order:
the kernels are compiled without fast-math, and Numba does not fuse a × b + c into an FMA
(``jit``). So they return the same bits on every CPU, with or without AVX2, AVX-512 or FMA,
whatever the C library, compiled or under ``NUMBA_DISABLE_JIT=1``.

Accuracy
--------
Each result is the double nearest the true value in all but rare cases (about one
argument in 10⁴, checked against 300-bit ``mpmath`` in ``tests/test_detmath.py``), and
within 0.51 ulp always: reduced arguments are held in double-double arithmetic (a value
as the unevaluated sum hi + lo of two doubles, exact to about 2⁻¹⁰⁰) and the leading
terms of each series are summed with their rounding errors carried along (compensated
Horner), the small ones in plain double. So the results agree with a good C library as
often as two C libraries agree with each other.
``sin``, ``cos`` and ``tan`` reduce the argument with π/2 to 160 bits for |x| < 8e5 rad;
beyond, it is first reduced modulo 2π in double: still the same bits everywhere, with an
error that grows with |x|. ``exp`` results below 2⁻¹⁰²² (x < −708.4) are subnormal and
rounded twice, within 1 ulp. Arguments below 2⁻⁹⁶⁰ (never a distance or angle here) may
lose accuracy in the double-double products.

Methods
-------
* sin, cos, tan: x = k·π/2 + r with π/2 in three parts of 33, 33 and 53 bits
  (Cody–Waite), r as a double-double with |r| ≤ π/4; the Taylor series of sin r (to r¹⁹)
  and cos r (to r²⁰); the quadrant k mod 4 picks ±sin r or ±cos r.
* atan: |x| > 1 is folded by atan x = π/2 − atan(1/x); then t ∈ [0, 1] by
  atan t = atan c + atan((t − c)/(1 + t·c)) about the nearest c of ¼, ½, ¾, 1 (none below
  3/16), leaving |u| ≤ 3/16 for the Taylor series of atan u (to u²⁹).
* atan2: the first-quadrant angle of the smaller over the larger magnitude, placed in
  its quadrant, with C99's results for signed zeros and infinities.
* asin x = atan2(x, √(1 − x²)), with 1 − x² and its root in double-double.
* powi: xⁿ by repeated squaring in double-double.
* exp: x = k·ln 2 + r (ln 2 in parts of 32 and 53 bits), |r| ≤ ½ ln 2, Taylor to r¹⁷,
  scaled by 2ᵏ with ``ldexp``.
* hypot: √(x² + y²) with x² + y² and its root in double-double, scaled by a power of two
  where the squares would overflow or underflow.

Each function is a compiled ``kernel``, callable from Python and from other kernels; the
``*_array`` forms apply one elementwise to an array.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numba
import numpy as np
from numba.core import types
from numba.extending import intrinsic

from sonarnav.jit import inline_kernel, kernel


def _double_double(q: Fraction) -> tuple[float, float]:
    """``(hi, lo)``: the double nearest ``q`` and the double nearest what it leaves."""
    hi = float(q)
    return hi, float(q - Fraction(hi))


def _series(terms: list[Fraction]) -> tuple[np.ndarray, np.ndarray]:
    """The coefficients ``terms`` as two read-only arrays: their ``hi`` and ``lo`` parts
    (kernels read a global array as a constant)."""
    pairs = np.array([_double_double(t) for t in terms])
    hi, lo = pairs[:, 0].copy(), pairs[:, 1].copy()
    hi.flags.writeable = lo.flags.writeable = False
    return hi, lo


# Taylor coefficients of the reduced arguments (see "Methods"):
#   sin r = r·Σ SIN_i z^i,  cos r = Σ COS_i z^i,  atan u = u·Σ ATAN_i z^i  (z = r²)
#   exp r = Σ EXP_i r^i
SIN_HI, SIN_LO = _series([Fraction((-1) ** i, math.factorial(2 * i + 1)) for i in range(10)])
COS_HI, COS_LO = _series([Fraction((-1) ** i, math.factorial(2 * i)) for i in range(11)])
ATAN_HI, ATAN_LO = _series([Fraction((-1) ** i, 2 * i + 1) for i in range(15)])
EXP_HI, EXP_LO = _series([Fraction(1, math.factorial(i)) for i in range(18)])
# The leading coefficients held in double-double, the rest in double: each term after
# these is below 2⁻²⁰ of the result, so its rounding stays below 2⁻⁷⁰.
SIN_DD, COS_DD, ATAN_DD, EXP_DD = 3, 4, 3, 5

PI = float.fromhex("0x1.921fb54442d18p+1")              # the double nearest π ...
PI_LO = float.fromhex("0x1.1a62633145c07p-53")          # ... and π − PI
HALF_PI, HALF_PI_LO = 0.5 * PI, 0.5 * PI_LO
QUARTER_PI, QUARTER_PI_LO = 0.25 * PI, 0.25 * PI_LO
TWO_PI = 2.0 * PI

# π/2 = PIO2_1 + PIO2_2 + PIO2_3 to 2⁻¹²²: the first two carry 33 bits each, so k·PIO2_1
# and k·PIO2_2 are exact for |k| < 2²⁰
PIO2_1 = float.fromhex("0x1.921fb54400000p+0")
PIO2_2 = float.fromhex("0x1.0b4611a600000p-34")
PIO2_3 = float.fromhex("0x1.3198a2e037073p-69")
TWO_OVER_PI = float.fromhex("0x1.45f306dc9c883p-1")
REDUCE_LIMIT = 8.0e5                # |x| (rad) up to which |k| < 2¹⁹

# atan(c) = hi + lo at the fold points c = 1/4, 1/2, 3/4, 1
ATAN_C_HI = (float.fromhex("0x1.f5b75f92c80ddp-3"), float.fromhex("0x1.dac670561bb4fp-2"),
             float.fromhex("0x1.4978fa3269ee1p-1"), float.fromhex("0x1.921fb54442d18p-1"))
ATAN_C_LO = (float.fromhex("0x1.8ab6e3cf7afbdp-57"), float.fromhex("0x1.a2b7f222f65e2p-56"),
             float.fromhex("0x1.2419a87f2a458p-56"), float.fromhex("0x1.1a62633145c07p-55"))

# ln 2 = LN2_HI + LN2_LO to 2⁻⁸⁶: LN2_HI carries 32 bits, so k·LN2_HI is exact for
# |k| < 2²¹
LN2_HI = float.fromhex("0x1.62e42fee00000p-1")
LN2_LO = float.fromhex("0x1.a39ef35793c76p-33")
INV_LN2 = float.fromhex("0x1.71547652b82fep+0")
EXP_MAX = float.fromhex("0x1.62e42fefa39efp+9")        # exp overflows above this ...
EXP_MIN = -745.1332191019412                            # ... and is 0 below this

SPLIT = 134217729.0                 # 2²⁷ + 1: Dekker's split of a double into two halves
SCALE_UP = math.ldexp(1.0, 600)     # hypot's scaling of huge and tiny arguments
SCALE_DOWN = math.ldexp(1.0, -600)


# --- double-double arithmetic: error-free sums and products (Knuth, Dekker) -------------

@inline_kernel
def two_sum(a: float, b: float) -> tuple[float, float]:
    """``(s, e)`` with s = fl(a + b) and s + e = a + b exactly."""
    s = a + b
    t = s - a
    return s, (a - (s - t)) + (b - t)


@inline_kernel
def fast_two_sum(a: float, b: float) -> tuple[float, float]:
    """``two_sum`` for |a| ≥ |b| (or a = 0): three operations instead of six."""
    s = a + b
    return s, b - (s - a)


def _product_error_dekker(a: float, b: float, p: float) -> float:
    """a·b − p exactly, for p = fl(a·b), from the halves of a and b (Dekker's split)."""
    c = SPLIT * a
    ah = c - (c - a)
    al = a - ah
    c = SPLIT * b
    bh = c - (c - b)
    bl = b - bh
    return ((ah * bh - p) + ah * bl + al * bh) + al * bl


@intrinsic
def _fused_multiply_add(typingctx, a, b, c):
    """a·b + c rounded once: IEEE 754's fusedMultiplyAdd, exact by definition (the CPU's
    FMA instruction, or the C library's software ``fma`` on a CPU without one)."""
    def codegen(context, builder, signature, args):
        return builder.fma(*args)
    return types.float64(types.float64, types.float64, types.float64), codegen


@inline_kernel
def _product_error_fma(a: float, b: float, p: float) -> float:
    """a·b − p exactly, for p = fl(a·b): one fused multiply-add."""
    return _fused_multiply_add(a, b, -p)  # type: ignore[call-arg]


# Both give the exact error, so the same bits; compiled kernels take the shorter one,
# plain Python (NUMBA_DISABLE_JIT=1) the one it can run.
_product_error = (_product_error_dekker if getattr(numba.config, "DISABLE_JIT", False)
                  else _product_error_fma)


@inline_kernel
def two_prod(a: float, b: float) -> tuple[float, float]:
    """``(p, e)`` with p = fl(a·b) and p + e = a·b exactly."""
    p = a * b
    return p, _product_error(a, b, p)


@inline_kernel
def dd_add(ah: float, al: float, bh: float, bl: float) -> tuple[float, float]:
    """(ah + al) + (bh + bl) as a normalised double-double."""
    s, e = two_sum(ah, bh)
    return fast_two_sum(s, e + (al + bl))


@inline_kernel
def dd_mul(ah: float, al: float, bh: float, bl: float) -> tuple[float, float]:
    """(ah + al)·(bh + bl) as a normalised double-double."""
    p, e = two_prod(ah, bh)
    return fast_two_sum(p, e + (ah * bl + al * bh))


@inline_kernel
def dd_div(ah: float, al: float, bh: float, bl: float) -> tuple[float, float]:
    """(ah + al)/(bh + bl) as a normalised double-double (bh ≠ 0)."""
    q = ah / bh
    p, e = two_prod(q, bh)
    return fast_two_sum(q, (((ah - p) - e) + (al - q * bl)) / bh)


@inline_kernel
def _poly(zh: float, zl: float, hi, lo, n_dd: int) -> tuple[float, float]:
    """Σ c_i·z^i (c_i = hi[i] + lo[i], z = zh + zl) by Horner's rule: the terms from
    ``n_dd`` on in double, the first ``n_dd`` (< len(hi)) compensated (Graillat, Langlois
    and Louvet's CompHorner: the rounding error of each step, found exactly by
    ``two_prod`` and ``two_sum``, is carried in a second Horner sum), as accurate as
    double-double and about as fast as plain Horner. Returns a double-double."""
    n = hi.size
    acc = hi[n - 1]
    for i in range(n - 2, n_dd - 1, -1):
        acc = acc * zh + hi[i]
    err = 0.0
    for i in range(n_dd - 1, -1, -1):
        p, p_err = two_prod(acc, zh)
        s, s_err = two_sum(p, hi[i])
        err = err * zh + (((p_err + s_err) + acc * zl) + lo[i])
        acc = s
    return fast_two_sum(acc, err)


# --- sin, cos, tan --------------------------------------------------------------------

@inline_kernel
def _reduce(x: float) -> tuple[int, float, float]:
    """``(k mod 4, rh, rl)`` with x = k·π/2 + rh + rl, |rh| ≤ π/4 (x finite)."""
    if abs(x) > REDUCE_LIMIT:
        x = x % TWO_PI
    k = math.floor(x * TWO_OVER_PI + 0.5)
    rh, rl = two_sum(x - k * PIO2_1, -(k * PIO2_2))       # both products exact
    rh, rl = two_sum(rh, rl - k * PIO2_3)
    return int(k - 4.0 * math.floor(0.25 * k)), rh, rl


@inline_kernel
def _sin_dd(rh: float, rl: float) -> tuple[float, float]:
    """sin(rh + rl) for |rh| ≤ π/4: r·Σ SIN_i z^i with z = r²."""
    zh, zl = two_prod(rh, rh)
    zl += 2.0 * rh * rl
    ph, pl = _poly(zh, zl, SIN_HI, SIN_LO, SIN_DD)
    return dd_mul(rh, rl, ph, pl)


@inline_kernel
def _cos_dd(rh: float, rl: float) -> tuple[float, float]:
    """cos(rh + rl) for |rh| ≤ π/4: Σ COS_i z^i with z = r²."""
    zh, zl = two_prod(rh, rh)
    zl += 2.0 * rh * rl
    return _poly(zh, zl, COS_HI, COS_LO, COS_DD)


@kernel
def sin(x: float) -> float:
    """sin x (x in rad), the same bits on every machine (module docstring)."""
    if not math.isfinite(x):
        return x - x
    if x == 0.0:
        return x                                          # keeps the sign of −0
    quadrant, rh, rl = _reduce(x)
    if quadrant == 0:
        return _sin_dd(rh, rl)[0]
    if quadrant == 1:
        return _cos_dd(rh, rl)[0]
    if quadrant == 2:
        return -_sin_dd(rh, rl)[0]
    return -_cos_dd(rh, rl)[0]


@kernel
def cos(x: float) -> float:
    """cos x (x in rad), the same bits on every machine (module docstring)."""
    if not math.isfinite(x):
        return x - x
    quadrant, rh, rl = _reduce(x)
    if quadrant == 0:
        return _cos_dd(rh, rl)[0]
    if quadrant == 1:
        return -_sin_dd(rh, rl)[0]
    if quadrant == 2:
        return -_cos_dd(rh, rl)[0]
    return _sin_dd(rh, rl)[0]


@kernel
def tan(x: float) -> float:
    """tan x (x in rad), the same bits on every machine (module docstring)."""
    if not math.isfinite(x):
        return x - x
    if x == 0.0:
        return x
    quadrant, rh, rl = _reduce(x)
    sh, sl = _sin_dd(rh, rl)
    ch, cl = _cos_dd(rh, rl)
    if quadrant % 2 == 0:
        return dd_div(sh, sl, ch, cl)[0]
    return -dd_div(ch, cl, sh, sl)[0]


# --- atan, atan2, asin ----------------------------------------------------------------

@inline_kernel
def _atan01_dd(th: float, tl: float) -> tuple[float, float]:
    """atan(th + tl) for th + tl ∈ [0, 1], folded about the nearest c of ¼, ½, ¾, 1
    (none below 3/16): atan c + atan u with u = (t − c)/(1 + t·c), then u·Σ ATAN_i u²ⁱ."""
    ch, cl = 0.0, 0.0
    uh, ul = th, tl
    if th >= 0.1875:
        i = min(max(math.floor(4.0 * th + 0.5), 1), 4) - 1
        c = 0.25 * (i + 1)
        nh, nl = two_sum(th - c, tl)                  # th − c is exact (Sterbenz)
        dh, dl = two_prod(th, c)
        dh, dl = dd_add(1.0, 0.0, dh, dl + tl * c)
        uh, ul = dd_div(nh, nl, dh, dl)
        ch, cl = ATAN_C_HI[i], ATAN_C_LO[i]
    zh, zl = two_prod(uh, uh)
    zl += 2.0 * uh * ul
    ph, pl = _poly(zh, zl, ATAN_HI, ATAN_LO, ATAN_DD)
    ah, al = dd_mul(uh, ul, ph, pl)
    return dd_add(ch, cl, ah, al)


@inline_kernel
def _angle_dd(yh: float, yl: float, xh: float, xl: float) -> tuple[float, float]:
    """The angle of (x, y) in [0, π/2] for x, y ≥ 0, not both 0, x and y finite."""
    if yh <= xh:
        th, tl = dd_div(yh, yl, xh, xl)
        return _atan01_dd(th, tl)
    th, tl = dd_div(xh, xl, yh, yl)
    ah, al = _atan01_dd(th, tl)
    return dd_add(HALF_PI, HALF_PI_LO, -ah, -al)


@kernel
def atan(x: float) -> float:
    """atan x (rad, in [−π/2, π/2]), the same bits on every machine."""
    if x != x:
        return x
    a = abs(x)
    if a == math.inf:
        return math.copysign(HALF_PI, x)
    return math.copysign(_angle_dd(a, 0.0, 1.0, 0.0)[0], x)


@kernel
def atan2(y: float, x: float) -> float:
    """The angle of the point (x, y) (rad, in [−π, π]) as C's ``atan2`` defines it,
    signed zeros and infinities included; the same bits on every machine."""
    if x != x or y != y:
        return x + y
    ax, ay = abs(x), abs(y)
    if ax == math.inf and ay == math.inf:
        vh, vl = QUARTER_PI, QUARTER_PI_LO
    elif ay == 0.0 or ax == math.inf:
        vh, vl = 0.0, 0.0
    elif ay == math.inf or ax == 0.0:
        vh, vl = HALF_PI, HALF_PI_LO
    else:
        vh, vl = _angle_dd(ay, 0.0, ax, 0.0)
    if math.copysign(1.0, x) < 0.0:
        vh, vl = dd_add(PI, PI_LO, -vh, -vl)
    return math.copysign(vh, y)


@kernel
def asin(x: float) -> float:
    """asin x (rad, in [−π/2, π/2]) for x ∈ [−1, 1] (NaN outside); the same bits on
    every machine."""
    a = abs(x)
    if not a <= 1.0:
        return math.nan
    if a == 1.0:
        return math.copysign(HALF_PI, x)
    ph, pl = two_prod(a, a)
    dh, dl = dd_add(1.0, 0.0, -ph, -pl)                  # 1 − x²
    sh = math.sqrt(dh)
    qh, ql = two_prod(sh, sh)
    sl = (((dh - qh) - ql) + dl) / (2.0 * sh)            # √(1 − x²) = sh + sl
    return math.copysign(_angle_dd(a, 0.0, sh, sl)[0], x)


# --- powi, exp, hypot -----------------------------------------------------------------

@kernel
def powi(x: float, n: int) -> float:
    """x to the whole power n ≥ 0 (``x ** n`` is the C library's ``pow``), by repeated
    squaring in double-double; the same bits on every machine."""
    if n < 0:
        raise ValueError("powi takes a whole power n >= 0")
    rh, rl = 1.0, 0.0
    bh, bl = x, 0.0
    while n > 0:
        if n % 2 == 1:
            rh, rl = dd_mul(rh, rl, bh, bl)
        n //= 2
        if n > 0:
            bh, bl = dd_mul(bh, bl, bh, bl)
    return rh


@kernel
def exp(x: float) -> float:
    """e to the x, the same bits on every machine."""
    if x != x:
        return x
    if x > EXP_MAX:
        return math.inf
    if x < EXP_MIN:
        return 0.0
    k = math.floor(x * INV_LN2 + 0.5)
    rh, rl = two_sum(x - k * LN2_HI, -(k * LN2_LO))      # x − k·LN2_HI is exact
    return math.ldexp(_poly(rh, rl, EXP_HI, EXP_LO, EXP_DD)[0], int(k))


@inline_kernel
def _root_of_squares(ax: float, ay: float) -> float:
    sh, sl = two_prod(ax, ax)
    bh, bl = two_prod(ay, ay)
    sh, sl = dd_add(sh, sl, bh, bl)
    if sh == 0.0:
        return 0.0
    h = math.sqrt(sh)
    qh, ql = two_prod(h, h)
    return h + (((sh - qh) - ql) + sl) / (2.0 * h)


@kernel
def hypot(x: float, y: float) -> float:
    """√(x² + y²), the same bits on every machine (NaN if either is NaN and neither is
    infinite, as C's ``hypot``)."""
    ax, ay = abs(x), abs(y)
    if ax == math.inf or ay == math.inf:
        return math.inf
    if ax != ax or ay != ay:
        return ax + ay
    big = max(ax, ay)
    if big > 1e150:
        return _root_of_squares(ax * SCALE_DOWN, ay * SCALE_DOWN) * SCALE_UP
    if big < 1e-150:
        return _root_of_squares(ax * SCALE_UP, ay * SCALE_UP) * SCALE_DOWN
    return _root_of_squares(ax, ay)


# --- elementwise over arrays ----------------------------------------------------------

@kernel
def _sin_flat(x, out) -> None:
    for i in range(x.size):
        out[i] = sin(x[i])


@kernel
def _cos_flat(x, out) -> None:
    for i in range(x.size):
        out[i] = cos(x[i])


@kernel
def _asin_flat(x, out) -> None:
    for i in range(x.size):
        out[i] = asin(x[i])


@kernel
def _exp_flat(x, out) -> None:
    for i in range(x.size):
        out[i] = exp(x[i])


@kernel
def _atan2_flat(y, x, out) -> None:
    for i in range(x.size):
        out[i] = atan2(y[i], x[i])


@kernel
def _hypot_flat(x, y, out) -> None:
    for i in range(x.size):
        out[i] = hypot(x[i], y[i])


def _unary(flat, x) -> np.ndarray:
    a = np.array(x, dtype=float, order="C")         # a copy: the shape kept, 0-d too
    out = np.empty_like(a)
    flat(a.reshape(-1), out.reshape(-1))
    return out


def _binary(flat, a, b) -> np.ndarray:
    a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    a, b = np.array(a, order="C"), np.array(b, order="C")
    out = np.empty_like(a)
    flat(a.reshape(-1), b.reshape(-1), out.reshape(-1))
    return out


def sin_array(x) -> np.ndarray:
    """``sin`` of every element (rad); an array of ``x``'s shape."""
    return _unary(_sin_flat, x)


def cos_array(x) -> np.ndarray:
    """``cos`` of every element (rad); an array of ``x``'s shape."""
    return _unary(_cos_flat, x)


def asin_array(x) -> np.ndarray:
    """``asin`` of every element (rad); an array of ``x``'s shape."""
    return _unary(_asin_flat, x)


def exp_array(x) -> np.ndarray:
    """``exp`` of every element; an array of ``x``'s shape."""
    return _unary(_exp_flat, x)


def atan2_array(y, x) -> np.ndarray:
    """``atan2`` of every pair (rad), broadcast as NumPy does."""
    return _binary(_atan2_flat, y, x)


def hypot_array(x, y) -> np.ndarray:
    """``hypot`` of every pair, broadcast as NumPy does."""
    return _binary(_hypot_flat, x, y)
