"""Compiled kernels of the map-based pose correction (``sonarnav.jit``): the range a beam
would measure on the vehicle's own map, and the Gauss–Newton sums of a window of returns.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.jit import kernel
from sonarnav.mapping.kernels import beam_block, beam_rho

NORMAL_REACH = 3        # cells either side whose sharp cells give a surface's normal
HUBER_K = 1.5           # residuals beyond this many σ are down-weighted (Huber)
MIN_FACING = 0.5        # a surface seen more than 60° off its normal is not matched


@kernel
def nearest_in_beam(counts, grid, x: float, y: float, c: float, s: float, tan_a: float,
                    half_w: float, far: float, sharp: int) -> tuple[float, int, int]:
    """``(rho, ix, iy)``: the distance (m) from the sensor at ``(x, y)`` (m), looking along
    ``(c, s)``, to the centre of the nearest cell ``(ix, iy)`` of the beam out to ``far``
    (m) whose count is at least ``sharp``; ``rho`` = −1 when there is none. The cells and
    the cell test are the grid's own (``mapping.kernels.beam_block``, ``beam_rho``)."""
    ix0, ix1, iy0, iy1 = beam_block(grid, x, y, c, s, half_w, far)
    best, bix, biy = -1.0, -1, -1
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            if counts[iy, ix] < sharp:
                continue
            rho = beam_rho(grid, ix, iy, x, y, c, s, tan_a, half_w, far)
            if rho >= 0 and (best < 0 or rho < best):
                best, bix, biy = rho, ix, iy
    return best, bix, biy


@kernel
def surface_normal(counts, ix: int, iy: int, sharp: int, reach: int, ux: float,
                   uy: float) -> tuple[float, float, float, float, bool]:
    """``(nx, ny, mx, my, line)``: the unit normal of the mapped surface at cell
    ``(ix, iy)``, on the side of the unit vector ``(ux, uy)`` (towards the sensor;
    n·u > 0), the centroid of its sharp cells (cells from ``(ix, iy)``) and whether they
    lie along a line: the minor axis of the sharp cells within ``reach`` cells (their
    structure tensor), where major axis ≥ 4 × the minor; else ``(ux, uy)`` itself (a post,
    a corner, a lone cell) and ``line`` False."""
    height, width = counts.shape
    n, sx, sy, sxx, sxy, syy = 0, 0.0, 0.0, 0.0, 0.0, 0.0
    for jy in range(max(iy - reach, 0), min(iy + reach + 1, height)):
        for jx in range(max(ix - reach, 0), min(ix + reach + 1, width)):
            if counts[jy, jx] >= sharp:
                dx, dy = float(jx - ix), float(jy - iy)
                n += 1
                sx += dx
                sy += dy
                sxx += dx * dx
                sxy += dx * dy
                syy += dy * dy
    if n < 4:
        return ux, uy, 0.0, 0.0, False
    mx, my = sx / n, sy / n
    a, b, d = sxx / n - mx * mx, sxy / n - mx * my, syy / n - my * my
    half_trace, det = 0.5 * (a + d), a * d - b * b
    gap = math.sqrt(max(half_trace * half_trace - det, 0.0))
    major, minor = half_trace + gap, half_trace - gap
    if major <= 0.0 or major < 4.0 * max(minor, 0.0):
        return ux, uy, mx, my, False
    if abs(b) > 1e-12:                       # the eigenvector of the minor eigenvalue
        nx, ny = b, minor - a
    elif a <= d:
        nx, ny = 1.0, 0.0
    else:
        nx, ny = 0.0, 1.0
    norm = detmath.hypot(nx, ny)
    nx, ny = nx / norm, ny / norm
    if nx * ux + ny * uy < 0.0:
        nx, ny = -nx, -ny
    return nx, ny, mx, my, True


@kernel
def predicted_range(counts, grid, x: float, y: float, c: float, s: float, tan_a: float,
                    half_w: float, far: float, sharp: int) -> tuple[float, float, float, float]:
    """``(rho, nx, ny, facing)``: the range (m) the vehicle's map predicts for a return of
    the beam from ``(x, y)`` (m) along ``(c, s)`` out to ``far`` (m), the mapped
    surface's normal there (facing the sensor) and n·(−u), u the direction from the
    sensor to the surface's nearest sharp cell m (``nearest_in_beam``); ``rho`` = −1 when
    the beam sees no sharp cell.

    The grid votes a return at r on the band of cells whose centres lie r − h/2 … r + h/2
    from the sensor (``mapping.kernels.vote_reading``), so a surface at R is a band one
    cell thick whose middle is at R and whose nearest cell lies up to h/2 short of it:
    taking m's own distance would pull every match towards the vehicle. Where the sharp
    cells round m lie along a line (``surface_normal``) and face the beam (facing ≥
    ``MIN_FACING``), the prediction is the distance along u to that line through their
    centroid, n·(c̄ − p) / (n·u); else (a post, a corner, a grazing wall) m's distance.
    """
    rho, ix, iy = nearest_in_beam(counts, grid, x, y, c, s, tan_a, half_w, far, sharp)
    if rho <= 0:
        return -1.0, 0.0, 0.0, 0.0
    res = grid[2]
    mx = grid[0] + (ix + 0.5) * res
    my = grid[1] + (iy + 0.5) * res
    ux, uy = (mx - x) / rho, (my - y) / rho                # the sensor towards the cell
    nx, ny, ox, oy, line = surface_normal(counts, ix, iy, sharp, NORMAL_REACH, -ux, -uy)
    facing = -(nx * ux + ny * uy)                          # n faces the sensor: n·u < 0
    if line and facing >= MIN_FACING:
        rho = (nx * (mx + ox * res - x) + ny * (my + oy * res - y)) / -facing
    return rho, nx, ny, facing


@kernel
def match_sums(counts, grid, xs, ys, headings, ranges, pivot_x: float, pivot_y: float,
               dx: float, dy: float, dtheta: float, tan_a: float, half_w: float,
               gate: float, sigma_floor: float, sigma_frac: float, sharp: int,
               match_yaw: bool):
    """Gauss–Newton sums of a window of returns under the correction ``(dx, dy, dtheta)``
    (m, m, rad) of the pose track about the pivot (m): each return's range against the
    range its beam would measure on the vehicle's own map.

    Return i was placed at ``(xs[i], ys[i])`` along ``headings[i]`` and measured
    ``ranges[i]`` = r (m). Corrected, its sensor sits at p' = pivot + R(dθ)(p − pivot) + d
    and looks along h' = heading + dθ. Its beam on the map sees first the surface whose
    nearest sharp cell is m, at the range ρ̂ the map predicts (``predicted_range``). The
    residual is f = r − ρ̂. Moving
    the sensor by t moves the range by −n·t / (n·u), with u the direction from the
    sensor to m and n the mapped surface's normal at m facing the sensor
    (``surface_normal``): whether m is the foot of the perpendicular (u = −n) or lies on
    the beam's edge, a move along the wall changes no range. So J = [n_x, n_y,
    n·J⁹⁰(p' − pivot)] / |n·u|, the last entry (the lever along the track) only with
    ``match_yaw``. A return is not matched where the map sees nothing within r + ``gate``,
    an obstacle nearer than r − ``gate``, or the surface at grazing incidence
    (|n·u| < ``MIN_FACING``). Weight 1/σ², σ = max(``sigma_floor``, ``sigma_frac``·r),
    reduced by Huber's rule beyond ``HUBER_K``·σ.

    Returns ``(A, b, used, cost)`` for the update of ``NearestNeighbourCorrection``:
    A = Σ w JᵀJ (3 × 3), b = Σ w Jᵀ f (3,), the number of returns used and Σ w f².
    (Over 60 lines: one compiled loop over the returns; split, each return would cross a
    call between kernels for a few operations.)
    """
    A = np.zeros((3, 3))
    b = np.zeros(3)
    used = 0
    cost = 0.0
    ct, st = detmath.cos(dtheta), detmath.sin(dtheta)
    for i in range(xs.size):
        r = ranges[i]
        ox, oy = xs[i] - pivot_x, ys[i] - pivot_y
        px = pivot_x + ct * ox - st * oy + dx
        py = pivot_y + st * ox + ct * oy + dy
        h = headings[i] + dtheta
        ch, sh = detmath.cos(h), detmath.sin(h)
        rho, nx, ny, facing = predicted_range(counts, grid, px, py, ch, sh, tan_a, half_w,
                                              r + gate, sharp)
        if rho <= 0 or abs(r - rho) > gate:
            continue                  # nothing the return can be, or an obstacle nearer
        if facing < MIN_FACING:
            continue                                       # grazing: the range says little
        f = r - rho
        lx, ly = px - pivot_x, py - pivot_y
        jx, jy = nx / facing, ny / facing
        jac = (jx, jy, jx * -ly + jy * lx if match_yaw else 0.0)
        sigma = max(sigma_floor, sigma_frac * r)
        w = 1.0 / (sigma * sigma)
        if abs(f) > HUBER_K * sigma:           # Huber: a far residual weighs linearly
            w *= HUBER_K * sigma / abs(f)
        for m in range(3):
            b[m] += w * jac[m] * f
            for n in range(3):
                A[m, n] += w * jac[m] * jac[n]
        used += 1
        cost += w * f * f
    return A, b, used, cost


STATE = 5   # the dead-reckoned state: x, y (m), yaw (rad), gyro bias (rad/s), k (velocity
            # = k × flow: the correction of the flow's scale factor)


@kernel
def dead_reckon(state, P, forward: float, left: float, yaw_rate: float, dt: float,
                var_v: float, var_w: float, var_walk: float) -> None:
    """One odometry step of the estimate ``state`` = (x, y, yaw, gyro bias b, flow scale
    k) (m, m, rad, rad/s, 1) and its 5 × 5 covariance ``P``, in place.

    The yaw turns by (ω − b)·dt; the position moves by the body velocity (forward, left,
    m/s) times k, rotated to the mid-step yaw, as the vehicle model integrates
    (``vehicle``). P ← F P Fᵀ + G Q Gᵀ with F the Jacobian of the step in the state and
    Q = diag(var_v, var_v, var_w, var_walk) the variances of the two velocities, the yaw
    rate and the bias's walk over the step (m²/s², m²/s², rad²/s², rad²/s²); b and k
    change only as the corrections move them.
    """
    x, y, psi, b, k = state[0], state[1], state[2], state[3], state[4]
    dpsi = (yaw_rate - b) * dt
    mid = psi + 0.5 * dpsi
    c, s = detmath.cos(mid), detmath.sin(mid)
    ux = (forward * c - left * s) * dt        # the step as measured (m) ...
    uy = (forward * s + left * c) * dt
    dx, dy = k * ux, k * uy                  # ... and as the scale says it was
    state[0] = x + dx
    state[1] = y + dy
    state[2] = math.pi - (math.pi - (psi + dpsi)) % (2.0 * math.pi)
    F = np.eye(STATE)
    F[0, 2], F[0, 3], F[0, 4] = -dy, 0.5 * dy * dt, ux
    F[1, 2], F[1, 3], F[1, 4] = dx, -0.5 * dx * dt, uy
    F[2, 3] = -dt
    G = np.zeros((STATE, 4))
    G[0, 0], G[0, 1] = k * c * dt, -k * s * dt
    G[1, 0], G[1, 1] = k * s * dt, k * c * dt
    G[2, 2] = dt
    G[3, 3] = 1.0
    q = np.array([var_v, var_v, var_w, var_walk])
    FP = matmul(F, P)
    for i in range(STATE):
        for j in range(STATE):
            acc = 0.0
            for m in range(STATE):
                acc += FP[i, m] * F[j, m]
            for m in range(4):
                acc += G[i, m] * q[m] * G[j, m]
            P[i, j] = acc


@kernel
def matmul(A, B):
    """A·B of two small matrices, summed in index order (no BLAS: the same bits on
    every CPU)."""
    n, m, p = A.shape[0], A.shape[1], B.shape[1]
    out = np.zeros((n, p))
    for i in range(n):
        for j in range(p):
            acc = 0.0
            for k in range(m):
                acc += A[i, k] * B[k, j]
            out[i, j] = acc
    return out


@kernel
def solve(A, B):
    """X with A·X = B for a small square A, by Gaussian elimination with partial pivoting
    in a fixed order (no LAPACK: the same bits on every CPU)."""
    n, m = A.shape[0], B.shape[1]
    a = A.copy()
    x = B.copy()
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(a[row, col]) > abs(a[pivot, col]):
                pivot = row
        if pivot != col:
            for k in range(n):
                a[col, k], a[pivot, k] = a[pivot, k], a[col, k]
            for k in range(m):
                x[col, k], x[pivot, k] = x[pivot, k], x[col, k]
        d = a[col, col]
        for row in range(col + 1, n):
            f = a[row, col] / d
            for k in range(col, n):
                a[row, k] -= f * a[col, k]
            for k in range(m):
                x[row, k] -= f * x[col, k]
    for col in range(n - 1, -1, -1):
        for k in range(m):
            acc = x[col, k]
            for j in range(col + 1, n):
                acc -= a[col, j] * x[j, k]
            x[col, k] = acc / a[col, col]
    return x
