"""Compiled kernels of the particle filter (``particle_filter``): the particles' motion,
the weight a window of returns gives each particle on the vehicle's own map, systematic
resampling and the weighted moments. Sums run in index order: the same bits on every CPU.

A particle is a row (x, y, ψ, b, k): position (m), yaw (rad), gyro bias (rad/s) and the
correction of the flow's scale (velocity = k × flow), as the dead-reckoned state.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.jit import kernel
from sonarnav.localization.kernels import predicted_range


@kernel
def propagate(particles, forward: float, left: float, yaw_rate: float, dt: float, noise,
              sigma_v: float, sigma_w: float, walk: float) -> None:
    """Move every particle by one odometry sample, in place: each with its own draw of
    the sensors' noise (``noise``: N × 4 standard normals; σ ``sigma_v`` m/s on both flow
    axes, ``sigma_w`` rad/s on the gyro, ``walk`` rad/s on the bias over the step), its
    own bias and its own scale: ψ ← ψ + (ω − b + n_w)·dt, (x, y) ← (x, y) +
    k·R(ψ + ½Δψ)·(v_f + n_f, v_l + n_l)·dt, b ← b + n_b."""
    for i in range(particles.shape[0]):
        b = particles[i, 3] + walk * noise[i, 3]
        particles[i, 3] = b
        psi = particles[i, 2]
        dpsi = (yaw_rate - b + sigma_w * noise[i, 2]) * dt
        mid = psi + 0.5 * dpsi
        c, s = detmath.cos(mid), detmath.sin(mid)
        vf = forward + sigma_v * noise[i, 0]
        vl = left + sigma_v * noise[i, 1]
        k = particles[i, 4]
        particles[i, 0] += k * (vf * c - vl * s) * dt
        particles[i, 1] += k * (vf * s + vl * c) * dt
        particles[i, 2] = math.pi - (math.pi - (psi + dpsi)) % (2.0 * math.pi)


@kernel
def weigh(counts, grid, xs, ys, headings, ranges, tan_a: float, half_w: float,
          gate: float, sigma_floor: float, sigma_frac: float, sharp: int, log_w) -> None:
    """Add to ``log_w`` (N,) the log-likelihood of M returns for each particle: return j
    seen from particle i's sensor pose ``(xs[j, i], ys[j, i])`` along ``headings[j, i]``
    measured ``ranges[j]`` = r (m). The map predicts the range ρ̂
    (``kernels.predicted_range``, as ``nn-correction`` matches); the residual f = r − ρ̂
    counts −½ f²/σ², σ = max(``sigma_floor``, ``sigma_frac``·r), truncated at the gate:
    a return the map cannot explain (nothing within r + gate, an obstacle nearer than
    r − gate: a new obstacle or a spurious echo) counts as a residual of ``gate`` — a
    robust (truncated Gaussian) likelihood, so one stray echo cannot wipe a particle out.
    """
    for i in range(log_w.size):
        acc = 0.0
        for j in range(ranges.size):
            r = ranges[j]
            h = headings[j, i]
            rho, _, _, _ = predicted_range(counts, grid, xs[j, i], ys[j, i], detmath.cos(h),
                                           detmath.sin(h), tan_a, half_w, r + gate, sharp)
            f = gate if rho <= 0 else min(abs(r - rho), gate)
            sigma = max(sigma_floor, sigma_frac * r)
            acc -= 0.5 * f * f / (sigma * sigma)
        log_w[i] += acc


@kernel
def normalised(log_w):
    """The weights exp(log w − max) / Σ, and the effective sample size 1 / Σ w²."""
    top = log_w.max()
    w = np.empty(log_w.size)
    total = 0.0
    for i in range(log_w.size):
        w[i] = detmath.exp(log_w[i] - top)
        total += w[i]
    sq = 0.0
    for i in range(w.size):
        w[i] /= total
        sq += w[i] * w[i]
    return w, 1.0 / sq


@kernel
def resample(particles, w, u0: float):
    """Systematic resampling: N draws at u0 + i/N (``u0`` uniform in [0, 1/N)) from the
    cumulative weights; returns the new particles (N × 5)."""
    n = particles.shape[0]
    out = np.empty_like(particles)
    cumulative, j = w[0], 0
    for i in range(n):
        u = u0 + i / n
        while u > cumulative and j < n - 1:
            j += 1
            cumulative += w[j]
        out[i, :] = particles[j, :]
    return out


@kernel
def moments(particles, w):
    """The weighted mean (5,) — the yaw as the circular mean — and the weighted 3 × 3
    covariance of (x, y, ψ) about it (yaw differences wrapped to ±π)."""
    mean = np.zeros(5)
    cs, sn = 0.0, 0.0
    for i in range(particles.shape[0]):
        for m in (0, 1, 3, 4):
            mean[m] += w[i] * particles[i, m]
        cs += w[i] * detmath.cos(particles[i, 2])
        sn += w[i] * detmath.sin(particles[i, 2])
    mean[2] = detmath.atan2(sn, cs)
    cov = np.zeros((3, 3))
    d = np.zeros(3)
    for i in range(particles.shape[0]):
        d[0] = particles[i, 0] - mean[0]
        d[1] = particles[i, 1] - mean[1]
        d[2] = math.pi - (math.pi - (particles[i, 2] - mean[2])) % (2.0 * math.pi)
        for a in range(3):
            for b in range(3):
                cov[a, b] += w[i] * d[a] * d[b]
    return mean, cov
