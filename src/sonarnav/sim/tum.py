"""Trajectories in the TUM format, as ``evo`` (``evo_ape``, ``evo_rpe``, ``evo_traj``) and
the TUM RGB-D benchmark tools read them: one line per pose, ``timestamp tx ty tz qx qy qz
qw`` (s, m, unit quaternion), space-separated, ``#`` comments.

A flight gives two: the true path and the on-board estimate, sampled at every physics
tick. Both are planar (z = 0, the quaternion a rotation about z by the yaw), so
``evo_ape tum truth.tum estimate.tum`` reports the planar position error that
``Episode.pose_error.ate_rmse_m`` reports, without alignment.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sonarnav import detmath


def tum_lines(t, x, y, yaw) -> list[str]:
    """The TUM lines of a planar trajectory: times ``t`` (s), positions ``x``, ``y`` (m)
    and yaws ``yaw`` (rad), arrays of one length."""
    half = 0.5 * np.asarray(yaw, dtype=float)
    qz, qw = detmath.sin_array(half), detmath.cos_array(half)
    return [f"{ti:.6f} {xi:.6f} {yi:.6f} 0.000000 0.000000 0.000000 {zi:.9f} {wi:.9f}"
            for ti, xi, yi, zi, wi in zip(t, x, y, qz, qw, strict=True)]


def save_trajectories(trace, stem: str | Path) -> list[Path]:
    """Write ``STEM_truth.tum`` and ``STEM_estimate.tum`` of a flight's ``Trace``; returns
    the two paths."""
    stem = Path(stem)
    paths = []
    for name, (x, y, yaw) in (("truth", (trace.x, trace.y, trace.yaw)),
                              ("estimate", (trace.est_x, trace.est_y, trace.est_yaw))):
        path = stem.with_name(f"{stem.name}_{name}.tum")
        header = f"# {name} pose of a sonarnav flight: timestamp tx ty tz qx qy qz qw\n"
        path.write_text(header + "\n".join(tum_lines(trace.t, x, y, yaw)) + "\n")
        paths.append(path)
    return paths
