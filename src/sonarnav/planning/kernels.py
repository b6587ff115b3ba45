"""Compiled kernel of VFH+ (``sonarnav.jit``): steps 1–4 of the polar view at one pose in
one pass over the active window; the reference is ``vfh_plus.polar_view_reference``."""

from __future__ import annotations

import math

import numpy as np

from sonarnav.jit import TWO_PI, angle_diff, kernel

MASK_EPS = 1e-9   # tolerance (rad) of the turn limits in the masked histogram (4.18)


@kernel
def polar_view_kernel(counts, grid, x: float, y: float, yaw: float, threshold: int,
                      factor, incidence, table_dx, table_dy, r_t: float, reach: float,
                      tau_low: float, tau_high: float, previous):
    """The VFH+ histograms at ``(x, y, yaw)`` (m, rad) on the certainty ``counts``.

    ``grid`` = (origin_x, origin_y, resolution, width, height); ``factor``, ``incidence``
    (as bool), ``table_dx``/``table_dy`` come from ``ActiveWindow``; ``r_t`` (m) is the
    turn radius, ``reach`` = (r_t + r_obs)² (m², computed by the caller as the reference
    does); ``previous`` the binary histogram H^b_{n−1} (bool (K,)).

    Returns ``(magnitudes, primary, binary, masked, left_span, right_span)``: eq. 4.4,
    4.10–4.11 (magnitudes are whole numbers, so the sums are exact in any order), 4.13,
    4.14–4.17 (over the occupied cells measured from the true position, ``math.atan2``
    for β) and 4.18, as the reference computes them.
    """
    size = factor.shape[0]
    n_sectors = incidence.shape[1]
    half = size // 2
    ox, oy, res = grid[0], grid[1], grid[2]
    width, height = int(grid[3]), int(grid[4])
    ix = math.floor((x - ox) / res)
    iy = math.floor((y - oy) / res)
    shift_x = (ox + (ix + 0.5) * res) - x
    shift_y = (oy + (iy + 0.5) * res) - y
    sin_h, cos_h = math.sin(yaw), math.cos(yaw)
    rx, ry = r_t * sin_h, -r_t * cos_h         # right turning centre (4.14)
    lx, ly = -r_t * sin_h, r_t * cos_h         # left turning centre
    magnitudes = np.zeros((size, size))
    primary = np.zeros(n_sectors)
    left_span = math.pi
    right_span = math.pi
    for j in range(size):
        gy = iy - half + j
        for i in range(size):
            gx = ix - half + i
            inside = 0 <= gy < height and 0 <= gx < width
            c = counts[gy, gx] if inside else 0       # beyond the grid reads 0 (free)
            if c < threshold:
                continue
            m = float(c) * float(c) * factor[j, i]                      # eq. 4.4
            magnitudes[j, i] = m
            if m != 0.0:
                cell = j * size + i
                for k in range(n_sectors):                              # eq. 4.10–4.11
                    if incidence[cell, k]:
                        primary[k] += m
            if j == half and i == half:
                continue
            dx = table_dx[j, i] + shift_x                               # from the vehicle
            dy = table_dy[j, i] + shift_y
            beta = math.atan2(dy, dx)
            ccw = angle_diff(beta, yaw)
            cw = angle_diff(yaw, beta)
            if ccw >= 0 and (lx - dx) * (lx - dx) + (ly - dy) * (ly - dy) < reach:
                left_span = min(left_span, ccw)                         # eq. 4.16
            if cw >= 0 and (rx - dx) * (rx - dx) + (ry - dy) * (ry - dy) < reach:
                right_span = min(right_span, cw)                        # eq. 4.17
    binary = np.empty(n_sectors, dtype=np.bool_)
    masked = np.empty(n_sectors, dtype=np.bool_)
    alpha = TWO_PI / n_sectors
    for k in range(n_sectors):
        h = primary[k]
        binary[k] = True if h > tau_high else (False if h < tau_low else previous[k])
        direction = k * alpha
        ccw = angle_diff(direction, yaw)
        cw = angle_diff(yaw, direction)
        reachable = ((ccw >= 0 and ccw <= left_span + MASK_EPS)
                     or (cw >= 0 and cw <= right_span + MASK_EPS))
        masked[k] = binary[k] or not reachable                          # eq. 4.18
    return magnitudes, primary, binary, masked, left_span, right_span


@kernel
def candidate_sectors(free, target_sector: float, s_max: int):
    """``histogram.candidate_directions`` compiled: the candidate directions (float
    sectors, in [0, K)) of the openings of ``free`` (bool (K,)), in the same order and
    arithmetic, duplicates within 1e-9 sector dropped."""
    n = free.size
    kt = target_sector % n
    out = np.empty(3 * n + 1)
    count = 0
    n_free = 0
    first_blocked = -1
    for k in range(n):
        if free[k]:
            n_free += 1
        elif first_blocked < 0:
            first_blocked = k
    if n_free == n:
        out[0] = kt
        count = 1
    elif n_free > 0:
        start, length = -1, 0
        for step in range(1, n + 1):        # once round, ending on first_blocked
            k = (first_blocked + step) % n
            if free[k]:
                if start < 0:
                    start, length = k, 0
                length += 1
                continue
            if start < 0:
                continue
            last = start + length - 1
            if length < s_max:
                out[count] = (start + (length - 1) / 2) % n
                count += 1
            else:
                out[count] = (start - 0.5 + s_max / 2) % n          # c_r
                out[count + 1] = (last + 0.5 - s_max / 2) % n       # c_l
                count += 2
                if (kt - (start - 0.5)) % n <= length:
                    out[count] = kt
                    count += 1
            start = -1
    unique = np.empty(count)
    kept = 0
    for a in range(count):
        c = out[a]
        fresh = True
        for b in range(kept):
            d = (c - unique[b]) % n
            if min(d, n - d) <= 1e-9:
                fresh = False
                break
        if fresh:
            unique[kept] = c
            kept += 1
    return unique[:kept]


@kernel
def window_free_distance(counts, explored, echoed, grid, x: float, y: float, size: int,
                         threshold: int, undeclared_from: int, heading: float,
                         radius: float, radius2: float, table_dx, table_dy) -> float:
    """``clearance.free_distance`` along ``heading`` (rad) over the blocking cells of the
    ``size × size`` window around ``(x, y)`` (m), the vehicle's own cell excepted.

    A cell blocks when its count is at or above ``threshold``; with ``undeclared_from``
    >= 0 also when it is not yet declared free (``CertaintyGrid.undeclared_window``: not
    explored, or echoed with a count >= ``undeclared_from``). Cells beyond the grid read
    0 and are explored. ``radius2`` = radius² (m², as the caller computes it); the
    offsets and arithmetic are those of ``cell_offsets`` and ``free_distance``.
    """
    half = size // 2
    ox, oy, res = grid[0], grid[1], grid[2]
    width, height = int(grid[3]), int(grid[4])
    ix = math.floor((x - ox) / res)
    iy = math.floor((y - oy) / res)
    shift_x = (ox + (ix + 0.5) * res) - x
    shift_y = (oy + (iy + 0.5) * res) - y
    ux, uy = math.cos(heading), math.sin(heading)
    best = math.inf
    for j in range(size):
        gy = iy - half + j
        for i in range(size):
            if j == half and i == half:
                continue
            gx = ix - half + i
            inside = 0 <= gy < height and 0 <= gx < width
            c = counts[gy, gx] if inside else 0
            block = c >= threshold
            if not block and undeclared_from >= 0 and inside:
                block = (not explored[gy, gx]) or (echoed[gy, gx] and c >= undeclared_from)
            if not block:
                continue
            dx = table_dx[j, i] + shift_x
            dy = table_dy[j, i] + shift_y
            along = dx * ux + dy * uy
            across = abs(dy * ux - dx * uy)
            if along > 0 and across < radius:
                best = min(best, along - math.sqrt(radius2 - across * across))
    return best
