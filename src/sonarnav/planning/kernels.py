"""Compiled kernel of VFH+ (``sonarnav.jit``): steps 1–4 of the polar view at one pose in
one pass over the active window; the reference is ``vfh_plus.polar_view_reference``."""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.jit import TWO_PI, angle_diff, kernel

MASK_EPS = 1e-9   # tolerance (rad) of the turn limits in the masked histogram (4.18)


@kernel
def vehicle_cell(grid, x: float, y: float) -> tuple[int, int, float, float]:
    """The grid cell ``(ix, iy)`` holding ``(x, y)`` (m) and the offset (m) of its centre
    from the point: ``world_to_cell``, then ``cell_to_world`` minus the point, as the
    references (``cell_offsets``) measure window cells from the true position. ``grid`` =
    (origin_x, origin_y, resolution, width, height)."""
    ox, oy, res = grid[0], grid[1], grid[2]
    ix = math.floor((x - ox) / res)
    iy = math.floor((y - oy) / res)
    return ix, iy, (ox + (ix + 0.5) * res) - x, (oy + (iy + 0.5) * res) - y


@kernel
def polar_view_kernel(counts, grid, x: float, y: float, yaw: float, threshold: int,
                      factor, run_first, run_count, table_dx, table_dy, r_t: float,
                      reach: float, tau_low: float, tau_high: float, previous):
    """The VFH+ histograms at ``(x, y, yaw)`` (m, rad) on the certainty ``counts``.

    (Over 60 lines: steps 1–4 are one pass over the window — each occupied cell's
    magnitude, its sectors of the primary histogram and its bearing on the turn limits
    together — and the mask a second loop, so that a view costs one compiled call.)

    ``grid`` = (origin_x, origin_y, resolution, width, height); ``factor``,
    ``run_first``/``run_count`` (the incidence table as runs of sectors,
    ``ActiveWindow.incidence_runs``), ``table_dx``/``table_dy`` come from
    ``ActiveWindow``; ``r_t`` (m) is the
    turn radius, ``reach`` = (r_t + r_obs)² (m², computed by the caller as the reference
    does); ``previous`` the binary histogram H^b_{n−1} (bool (K,)).

    Returns ``(magnitudes, primary, binary, masked, left_span, right_span)``: eq. 4.4,
    4.10–4.11 (magnitudes are whole numbers, so the sums are exact in any order), 4.13,
    4.14–4.17 (over the occupied cells measured from the true position, ``math.atan2``
    for β) and 4.18, as the reference computes them.
    """
    size = factor.shape[0]
    n_sectors = previous.size
    half = size // 2
    width, height = int(grid[3]), int(grid[4])
    ix, iy, shift_x, shift_y = vehicle_cell(grid, x, y)
    sin_h, cos_h = detmath.sin(yaw), detmath.cos(yaw)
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
                k = run_first[cell]
                for _ in range(run_count[cell]):                        # eq. 4.10–4.11
                    primary[k] += m
                    k += 1
                    if k == n_sectors:
                        k = 0
            if j == half and i == half:
                continue
            dx = table_dx[j, i] + shift_x                               # from the vehicle
            dy = table_dy[j, i] + shift_y
            near_left = (lx - dx) * (lx - dx) + (ly - dy) * (ly - dy) < reach
            near_right = (rx - dx) * (rx - dx) + (ry - dy) * (ry - dy) < reach
            if not (near_left or near_right):
                continue                         # on neither turning circle's reach
            beta = detmath.atan2(dy, dx)
            if near_left:
                ccw = angle_diff(beta, yaw)
                if ccw >= 0:
                    left_span = min(left_span, ccw)                     # eq. 4.16
            if near_right:
                cw = angle_diff(yaw, beta)
                if cw >= 0:
                    right_span = min(right_span, cw)                    # eq. 4.17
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
    width, height = int(grid[3]), int(grid[4])
    ix, iy, shift_x, shift_y = vehicle_cell(grid, x, y)
    ux, uy = detmath.cos(heading), detmath.sin(heading)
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


@kernel
def sector_delta(c1: float, c2: float, n_sectors: int) -> float:
    """Eq. 4.21 for two float sectors (``geometry.sector_delta``), compiled."""
    d = (c1 - c2) % n_sectors
    return min(d, n_sectors - d)


@kernel
def initial_costs(candidates, target: float, heading: float, previous: float,
                  n_sectors: int, mu1: float, mu2: float, mu3: float):
    """Eq. 4.20 for every candidate (``vfh_plus.initial_cost``, compiled): g0(c) =
    μ1·Δ(c, k_t) + μ2·Δ(c, θ/α) + μ3·Δ(c, k_{d,n−1}), in the same order of arithmetic."""
    out = np.empty(candidates.size)
    for i in range(candidates.size):
        c = candidates[i]
        out[i] = (mu1 * sector_delta(c, target, n_sectors)
                  + mu2 * sector_delta(c, heading, n_sectors)
                  + mu3 * sector_delta(c, previous, n_sectors))
    return out


@kernel
def search_children(x: float, y: float, yaw: float, speed: float, node_sector: float,
                    depth: int, candidates, target: float, previous: float,
                    goal_x: float, goal_y: float, weights, discounts, motion):
    """The children of one VFH* search node (``vfh_star._children_reference``, compiled).

    (Over 60 lines: the projected step, k_e, the edge cost and the heuristic of a child
    are one loop body, the arithmetic of ``project_step``, ``project_arc`` and the cost
    functions written out in their order, so that a node's children cost one call.)

    For each candidate sector ``c`` of the node's view: the step projected towards it
    (``project_step``, or ``project_arc`` when ``motion[5]`` is 0), its effective
    direction k_e (4.23), its edge cost — eq. 4.20 from the root (``node_sector`` nan,
    ``previous`` = k_{d,n−1}) or 4.22 from a node at ``depth`` >= 1 — and the heuristic
    4.24 at the child. ``weights`` = (μ1, μ2, μ3, μ1', μ2', μ3'), ``discounts[i]`` = λ^i
    (computed by the caller as the reference does), ``motion`` = (d_s, v_max, ω_max,
    a_max, R, slow_off_nose, K). Returns an array with one row per candidate:
    (x, y, yaw (wrapped), speed, k_e, cost, h).
    """
    d_s, v_max, a_max, r = motion[0], motion[1], motion[3], motion[4]
    slow_off_nose = motion[5] != 0.0
    k = int(motion[6])
    alpha = TWO_PI / k
    out = np.empty((candidates.size, 7))
    for n in range(candidates.size):
        c = candidates[n]
        heading = math.pi - (math.pi - c * alpha) % TWO_PI          # sector_angle
        e0 = angle_diff(heading, yaw)
        s = 1.0 if e0 >= 0 else -1.0
        if slow_off_nose:                                           # project_step
            u_a = min(abs(e0), math.pi / 2)
            turn_path = r * detmath.sin(u_a)
            if turn_path >= d_s:
                u_b = detmath.asin(max(detmath.sin(u_a) - d_s / r, 0.0))
                straight = 0.0
            else:
                u_b = 0.0
                straight = d_s - turn_path
            dx = 0.5 * r * ((u_a - u_b) * detmath.cos(heading)
                            + (detmath.sin(heading - 2 * s * u_b)
                               - detmath.sin(heading - 2 * s * u_a)) / (2 * s))
            dy = 0.5 * r * ((u_a - u_b) * detmath.sin(heading)
                            + (detmath.cos(heading - 2 * s * u_a)
                               - detmath.cos(heading - 2 * s * u_b)) / (2 * s))
            dx += straight * detmath.cos(heading)
            dy += straight * detmath.sin(heading)
            end_speed = v_max * detmath.cos(u_b)
            child_yaw = heading - s * u_b
        else:                                                       # project_arc
            phi = min(abs(e0), d_s / r)
            dx = s * r * (detmath.sin(yaw + s * phi) - detmath.sin(yaw))
            dy = s * r * (detmath.cos(yaw) - detmath.cos(yaw + s * phi))
            if phi >= abs(e0):
                straight = d_s - r * phi
                dx += straight * detmath.cos(heading)
                dy += straight * detmath.sin(heading)
            end_speed = v_max
            child_yaw = yaw + s * phi
        end_speed = min(end_speed, math.sqrt(speed * speed + 2 * a_max * d_s))
        cx, cy = x + dx, y + dy
        child_yaw = math.pi - (math.pi - child_yaw) % TWO_PI       # Pose wraps its yaw
        ke = (detmath.atan2(cy - y, cx - x) / alpha) % k               # eq. 4.23
        node_heading = yaw / alpha
        if math.isnan(node_sector):                                 # eq. 4.20 (root)
            cost = (weights[0] * sector_delta(c, target, k)
                    + weights[1] * sector_delta(c, node_heading, k)
                    + weights[2] * sector_delta(c, previous, k))
        else:                                                       # eq. 4.22
            deviation = max(sector_delta(c, target, k), sector_delta(ke, target, k))
            cost = discounts[depth] * (weights[3] * deviation
                                       + weights[4] * sector_delta(c, node_heading, k)
                                       + weights[5] * sector_delta(c, node_sector, k))
        child_target = (detmath.atan2(goal_y - cy, goal_x - cx) / alpha) % k
        child_heading = child_yaw / alpha                           # eq. 4.24
        h = discounts[depth + 1] * (weights[4] * sector_delta(child_target, child_heading, k)
                                    + weights[5] * sector_delta(child_target, c, k))
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = cx, cy, child_yaw, end_speed
        out[n, 4], out[n, 5], out[n, 6] = ke, cost, h
    return out
