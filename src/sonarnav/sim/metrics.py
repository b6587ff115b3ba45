"""Behaviour measures computed from a recorded ``Trace`` (after the flight)."""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.geometry import angle_diff


def heading_reversals(trace, *, min_deg: float = 10.0) -> int:
    """How often the commanded heading switches sides of the goal direction (chatter).

    For every decision, the side is the sign of the angle (rad) from the bearing to the
    goal to the commanded heading, when that angle exceeds ``min_deg`` degrees (smaller
    deviations count as heading at the goal and keep the previous side). A reversal is a
    change of side between successive decisions: passing an obstacle on the left, then
    on the right, then on the left again counts 2. Thesis §5.1, figure 5.5.
    """
    threshold = math.radians(min_deg)
    sides = []
    for record in trace.decisions:
        command = record.decision.command
        deviation = angle_diff(command.heading, record.pose.bearing_to(trace.goal))
        if abs(deviation) > threshold and command.speed > 0:
            sides.append(np.sign(deviation))
    return int(np.count_nonzero(np.diff(sides))) if len(sides) > 1 else 0


def relative_pose_error(trace, delta_m: float = 1.0) -> np.ndarray:
    """The translation part of the relative pose error (m) of the on-board estimate over
    every stretch of ``delta_m`` metres of true path (as ``evo_rpe --delta 1 --delta_unit
    m`` computes it from the TUM files of ``fly --tum``): for each sample i and the first
    sample j at least ``delta_m`` further along the true path, the difference between
    the motion from i to j in the body frame of i, true and believed:
    ``|R(−ψ_i)(p_j − p_i) − R(−ψ̂_i)(p̂_j − p̂_i)|``.

    Returns one value per sample, that of the stretch starting there (nan where the rest
    of the path is shorter than ``delta_m``), so that ``trace.t`` gives it a time. Drift
    that accumulates shows as a steady RPE however long the flight; a correction that
    jumps shows as spikes. A rigid offset of the whole estimate gives 0, a scale error s
    over a straight flight |1 − s|·δ."""
    if not delta_m > 0:
        raise ValueError(f"delta_m must be > 0, got {delta_m!r}")
    x, y, yaw = (np.asarray(a, dtype=float) for a in (trace.x, trace.y, trace.yaw))
    ex, ey, eyaw = (np.asarray(a, dtype=float) for a in (trace.est_x, trace.est_y,
                                                         trace.est_yaw))
    along = np.concatenate([[0.0], np.cumsum(detmath.hypot_array(np.diff(x), np.diff(y)))])
    j = np.searchsorted(along, along + delta_m * (1.0 - 1e-12))
    i = np.flatnonzero(j < len(along))
    j = j[i]

    def local(px, py, heading):            # p_j − p_i in the frame of pose i
        dx, dy = px[j] - px[i], py[j] - py[i]
        c, s = detmath.cos_array(heading[i]), detmath.sin_array(heading[i])
        return c * dx + s * dy, c * dy - s * dx
    tx, ty = local(x, y, yaw)
    bx, by = local(ex, ey, eyaw)
    out = np.full(len(x), np.nan)
    out[i] = detmath.hypot_array(tx - bx, ty - by)
    return out
