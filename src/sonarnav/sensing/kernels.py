"""Compiled kernel of the sonar (``sonarnav.jit``): the nearest echo in a beam, walked
through the surface's ``Buckets``; the reference is ``sonar.nearest_echo_reference``."""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.jit import kernel
from sonarnav.world.kernels import bucket_range


@kernel
def slab(o: float, u: float, lo: float, hi: float, t0: float,
         t1: float) -> tuple[float, float]:
    """One axis of Liang–Barsky: ``[t0, t1]`` narrowed to the parameters where
    ``o + t·u`` lies in ``[lo, hi]``; an empty interval (t0 > t1) when a segment parallel
    to the axis lies outside it."""
    if u != 0.0:
        ta = (lo - o) / u
        tb = (hi - o) / u
        if ta > tb:
            ta, tb = tb, ta
        if ta > t0:
            t0 = ta
        if tb < t1:
            t1 = tb
    elif o < lo or o > hi:
        return 1.0, 0.0
    return t0, t1


@kernel
def ray_entry(ox: float, oy: float, ux: float, uy: float, length: float, x0: float,
              x1: float, y0: float, y1: float) -> float:
    """Parameter (m) where the segment ``o + t·u``, 0 <= t <= length, enters the box
    ``[x0, x1] × [y0, y1]``; ``math.inf`` if it misses it (Liang–Barsky, axis by axis as
    ``sonar._ray_entry``)."""
    t0, t1 = slab(ox, ux, x0, x1, 0.0, length)
    if t0 > t1:
        return math.inf
    t0, t1 = slab(oy, uy, y0, y1, t0, t1)
    return t0 if t0 <= t1 else math.inf


@kernel
def edge_echo2(dx: float, dy: float, half: float, rays, half_w: float) -> float:
    """Least squared distance (m²) at which an edge of the beam enters the square of half
    side ``half`` centred ``(dx, dy)`` from the sensor; ``rays`` rows are
    ``(ox, oy, ux, uy, length, f0)`` (``_BeamShape.rays``)."""
    best2 = math.inf
    for j in range(rays.shape[0]):
        t = ray_entry(rays[j, 0], rays[j, 1], rays[j, 2], rays[j, 3], rays[j, 4],
                      dx - half, dx + half, dy - half, dy + half)
        if t < math.inf:
            offset = rays[j, 5]
            along = offset + t
            r2 = t * t if offset == 0.0 else along * along + half_w * half_w
            if r2 < best2:
                best2 = r2
    return best2


@kernel
def beam_rays(shape, c: float, s: float):
    """The beam's edges along ``(c, s)`` as rows ``(ox, oy, ux, uy, length, f0)``, as
    ``sonar._BeamShape.rays``; ``shape`` as in ``nearest_echo2``."""
    cos_a, sin_a, half_w, shoulder, cone, far = (shape[1], shape[2], shape[3], shape[4],
                                                 shape[5], shape[6])
    straight = shoulder < far
    rays = np.zeros((4 if straight else 2, 6))
    row = 0
    for side in (1.0, -1.0):
        rays[row, 2] = cos_a * c - side * sin_a * s
        rays[row, 3] = cos_a * s + side * sin_a * c
        rays[row, 4] = cone
        row += 1
        if straight:
            rays[row, 0] = shoulder * c - side * half_w * s
            rays[row, 1] = shoulder * s + side * half_w * c
            rays[row, 2] = c
            rays[row, 3] = s
            rays[row, 4] = far - shoulder
            rays[row, 5] = shoulder
            row += 1
    return rays


@kernel
def nearest_echo2(x: float, y: float, c: float, s: float, shape, stretches, half: float,
                  buckets, start, xs, ys) -> float:
    """Squared distance (m²) of the nearest echo in the beam from ``(x, y)`` along
    ``(c, s)``; ``math.inf`` if no square meets it.

    ``shape`` = (tan_a, cos_a, sin_a, half_w, shoulder, cone, far, slack) of
    ``sonar._BeamShape``; ``stretches`` the forward distances ending the stretches
    searched in turn; ``buckets`` = (x0, y0, size, nx, ny). Square by square
    the arithmetic of ``sonar._scan_stretch`` and ``sonar._edge_echo``; the order in
    which squares are met differs, which changes only which squares are skipped as
    farther than the echo so far, never the least distance.
    """
    tan_a, cos_a, half_w, slack = shape[0], shape[1], shape[3], shape[7]
    rays = beam_rays(shape, c, s)
    diag = half * math.sqrt(2.0)
    diag_cone = diag / cos_a
    bx0, by0, size = buckets[0], buckets[1], buckets[2]
    nx, ny = int(buckets[3]), int(buckets[4])
    best2 = math.inf
    near = 0.0
    for end in stretches:
        mid = 0.5 * (near + end)
        radius = detmath.hypot(0.5 * (end - near), min(end * tan_a, half_w)) + diag + slack
        cx, cy = x + mid * c, y + mid * s
        ix0, ix1 = bucket_range(cx - radius, cx + radius, bx0, size, nx)
        iy0, iy1 = bucket_range(cy - radius, cy + radius, by0, size, ny)
        for by in range(iy0, iy1 + 1):
            for bx in range(ix0, ix1 + 1):
                b = by * nx + bx
                for i in range(start[b], start[b + 1]):
                    dx = xs[i] - x
                    dy = ys[i] - y
                    forward = dx * c + dy * s
                    if forward < -diag:
                        continue
                    lateral = dy * c - dx * s
                    if lateral < 0.0:
                        lateral = -lateral
                    if lateral > half_w + diag or lateral > forward * tan_a + diag_cone:
                        continue
                    qx = dx - half if dx > half else (dx + half if dx < -half else 0.0)
                    qy = dy - half if dy > half else (dy + half if dy < -half else 0.0)
                    d2 = qx * qx + qy * qy
                    if d2 >= best2:
                        continue
                    q_lateral = qy * c - qx * s
                    if q_lateral < 0.0:
                        q_lateral = -q_lateral
                    if q_lateral <= (qx * c + qy * s) * tan_a and q_lateral <= half_w:
                        best2 = d2
                    else:
                        r2 = edge_echo2(dx, dy, half, rays, half_w)
                        if r2 < best2:
                            best2 = r2
        if best2 <= end * end:
            break
        near = end
    return best2
