"""Polar-histogram machinery shared by VFH, VFH+ and VFH* (thesis §4.1–4.2, eq. 4.4–4.18).

(Over 400 lines: one function per equation of §4.1–4.2, the references of the compiled polar view.)

Algorithm at a glance
---------------------
0. ``ActiveWindow``: tables computed once per parameter set for the ``w_s × w_s`` cells
   around the vehicle — direction β (4.12), distance d (4.7), magnitude factor
   a − b·d² (4.4), enlargement half-angle γ = arcsin(r_obs / d) (4.8–4.9) and the
   sectors each enlarged cell covers (4.11) as a (cells × K) incidence matrix.
1. Cell magnitudes (4.4): m = c*²·(a − b·d²), c* = c where c ≥ threshold, else 0.
2. VFH: polar obstacle density h_k = Σ m over the cells whose direction lies in
   sector k (4.5), then the smoothing of (4.6), circular in k.
3. VFH+: primary histogram H^p_k = Σ m·h' over the enlarged cells covering sector k
   (4.10–4.11) — one matrix product with the incidence table.
4. Binary histogram with hysteresis τ_low / τ_high against the previous one (4.13).
5. Masked histogram (4.14–4.18): the left and right turning circles of radius r_t
   limit the directions that can be reached without passing within r_obs of a cell
   (``turn_limits`` gives φ_l, φ_r; ``masked_histogram`` applies them).
6. Openings (runs of free sectors, circular) → candidate directions: the centre of a
   narrow opening; for a wide one (≥ s_max sectors) one direction s_max/2 sectors in
   from each border plus the target direction if it lies inside the opening.

Sector ``k`` is centred on the map-frame direction k·α (α = 2π / K, CCW from +x), as in
``sonarnav.geometry``. Histograms are arrays of shape ``(K,)``; in a binary or masked
histogram ``True`` means *blocked* (the thesis's H = 1). Candidate directions are
float sector indices: the target direction θ_t / α is generally not a whole sector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config, ConfigError
from sonarnav.geometry import angle_diff, sector_delta, sector_of, sector_width


def window_offsets(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell offsets ``(dx, dy)`` (in cells) of a ``size × size`` window from its centre."""
    half = size // 2
    r = np.arange(size) - half
    dx, dy = np.meshgrid(r, r)  # dx[j, i] = i - half, dy[j, i] = j - half
    return dx.astype(float), dy.astype(float)


def d_max_cells(window_cells: int) -> float:
    """d_max = (w_s − 1) / 2 (cells), eq. 4.4: the radius of the active window."""
    return (window_cells - 1) / 2


def magnitude_constants(d_max: float) -> tuple[float, float]:
    """Eq. 4.4: the constants ``(a, b)`` of the magnitude factor a − b·d².

    The thesis fixes only a − b·d_max² = 1 with a, b > 0. We take b = 1 per cell² (d in
    cells), hence a = 1 + d_max²: the factor falls from a at the vehicle to exactly 1 at
    the edge of the active window (257 … 1 for the default w_s = 33, d_max = 16).
    """
    b = 1.0
    a = 1.0 + b * d_max * d_max
    return a, b


@dataclass(frozen=True)
class Thresholds:
    """Histogram thresholds in magnitude units (eq. 4.4): VFH's single one on h'_k (4.6)
    and VFH+'s τ_low / τ_high of the hysteresis (4.13)."""

    vfh: float
    low: float
    high: float


def thresholds(config: Config, period_s: float) -> Thresholds:
    """The thresholds of ``config.planner`` for decisions every ``period_s`` (s); those
    left at 0 are derived.

    The thesis gives none. Derived rule: one just-confirmed cell (c = the grid's
    occupancy threshold) must block its sectors once it is nearer than
    d_b = v_max²/(2 a_max) + v_max·T + r_obs (m) — the stopping distance at full speed,
    plus one planner period T of flight, plus r_obs (4.8). With d_b in cells, eq. 4.4
    gives τ_high = c²·max(a − b·d_b², 1); τ_low = τ_high / 2 (the cell frees its sectors
    again a little farther out); VFH thresholds the smoothed h'_k, where a lone cell keeps
    l/(2l+1) of its magnitude, so its threshold is τ_high·l/(2l+1).
    """
    p, v = config.planner, config.vehicle
    reach_m = (v.max_speed_mps * v.max_speed_mps / (2 * v.max_accel_mps2)
               + v.max_speed_mps * period_s + config.r_obs_m)
    a, b = magnitude_constants(d_max_cells(p.window_cells))
    d_cells = reach_m / config.grid.cell_m
    c = config.grid.threshold
    high = p.tau_high or c * c * max(a - b * d_cells * d_cells, 1.0)
    low = p.tau_low or high / 2
    vfh = p.vfh_threshold or high * p.smoothing_l / (2 * p.smoothing_l + 1)
    if low > high:
        raise ConfigError(f"planner.tau_low ({low:g}) must be <= tau_high ({high:g}, "
                          "derived when 0)")
    return Thresholds(vfh=vfh, low=low, high=high)


def enlargement_angle(distance_m, r_obs: float):
    """Eq. 4.9: enlargement half-angle γ = arcsin(r_obs / d) (rad) of a cell at ``d`` (m).

    Clamped to π/2 where d ≤ r_obs: the enlarged cell then overlaps the vehicle and
    blocks the whole half-plane on its side. Scalars or arrays.
    """
    d = np.asarray(distance_m, dtype=float)
    with np.errstate(divide="ignore"):
        ratio = np.where(d > r_obs, r_obs / np.maximum(d, 1e-12), 1.0)
    gamma = detmath.asin_array(np.clip(ratio, 0.0, 1.0))
    if np.ndim(gamma) == 0:
        return float(gamma)
    return gamma


@dataclass(frozen=True, eq=False)
class ActiveWindow:
    """Per-cell tables of the ``w_s × w_s`` active window (built once, reused per decision).

    All arrays have shape ``(w_s, w_s)`` and follow the grid convention ``[j, i]`` (row 0
    at the bottom, vehicle cell at ``[w_s // 2, w_s // 2]``) unless stated; positions are
    relative to the centre of the vehicle's cell.

    Attributes
    ----------
    size, n_sectors, resolution, r_obs :
        w_s (cells), K, cell side (m) and r_obs = r_quadrotor + r_buffer (4.8, m).
    dx, dy : float arrays
        Cell-centre offsets from the vehicle's cell centre (m).
    distance_cells, distance_m : float arrays
        d of eq. 4.7, in cells (used by 4.4) and in metres (used by 4.9).
    direction : float array
        β of eq. 4.12 (rad, map frame, atan2 of the offsets).
    factor : float array
        a − b·d² of eq. 4.4 inside the circle d ≤ d_max, 0 outside it (the window's
        corners, where a − b·d² would turn negative) and at the vehicle's own cell.
    sector : int array
        The sector containing β (used by the VFH density 4.5).
    gamma : float array
        Enlargement half-angle γ of eq. 4.9 (rad), π/2 inside r_obs.
    incidence : float array, shape (w_s², K)
        h'_{i,j} of eq. 4.11 per cell (rows in ``ravel`` order): 1 where kα lies in
        [β − γ, β + γ], and always in the cell's own sector.
    """

    size: int
    n_sectors: int
    resolution: float
    r_obs: float
    dx: np.ndarray
    dy: np.ndarray
    distance_cells: np.ndarray
    distance_m: np.ndarray
    direction: np.ndarray
    factor: np.ndarray
    sector: np.ndarray
    gamma: np.ndarray
    incidence: np.ndarray

    @classmethod
    def build(cls, size: int, n_sectors: int, resolution: float,
              r_obs: float) -> ActiveWindow:
        """Compute the tables for a window of ``size`` cells of side ``resolution`` (m)."""
        if size < 3 or size % 2 == 0:
            raise ValueError(f"active window size must be an odd number >= 3 of cells, "
                             f"got {size!r}")
        if n_sectors < 1:
            raise ValueError(f"n_sectors must be >= 1, got {n_sectors!r}")
        if not resolution > 0 or r_obs < 0:
            raise ValueError(f"resolution must be > 0 m and r_obs >= 0 m, got "
                             f"{resolution!r} and {r_obs!r}")
        ox, oy = window_offsets(size)
        d2_cells = ox * ox + oy * oy              # whole numbers: exact in float64
        distance_cells = detmath.hypot_array(ox, oy)                   # eq. 4.7
        distance_m = distance_cells * resolution
        direction = detmath.atan2_array(oy, ox)                        # eq. 4.12
        d_max = d_max_cells(size)
        a, b = magnitude_constants(d_max)
        inside = (d2_cells > 0) & (d2_cells <= d_max * d_max)
        # a − b·d² from the integer d² (not hypot²): every magnitude c²·(a − b·d²) is then
        # a whole number, so histogram sums are exact in any summation order
        factor = np.where(inside, a - b * d2_cells, 0.0)               # eq. 4.4
        alpha = sector_width(n_sectors)
        sector = sector_of(direction, n_sectors)
        gamma = enlargement_angle(distance_m, r_obs)                   # eq. 4.9
        centres = np.arange(n_sectors) * alpha
        offset = np.abs(angle_diff(centres[None, :], direction.reshape(-1, 1)))
        covered = offset <= gamma.reshape(-1, 1) + 1e-12               # eq. 4.11
        covered[np.arange(size * size), sector.ravel()] = True
        covered &= inside.reshape(-1, 1)
        arrays = [ox * resolution, oy * resolution, distance_cells, distance_m, direction,
                  factor, sector, gamma, covered.astype(float)]
        for array in arrays:       # shared by every planner with these parameters
            array.setflags(write=False)
        return cls(size, n_sectors, float(resolution), float(r_obs), *arrays)

    @classmethod
    @lru_cache(maxsize=16)
    def cached(cls, size: int, n_sectors: int, resolution: float,
               r_obs: float) -> ActiveWindow:
        """``build``, once per parameter set in a process (the tables are read-only)."""
        return cls.build(size, n_sectors, resolution, r_obs)

    @cached_property
    def incidence_runs(self) -> tuple[np.ndarray, np.ndarray]:
        """``incidence`` as circular runs: per cell (``ravel`` order) the first covered
        sector and the number covered, so that row i of ``incidence`` is 1 exactly at the
        sectors ``(first[i] + t) mod K``, 0 <= t < ``count[i]``.

        The sectors within γ of β form one circular run, and the cell's own sector —
        the one nearest β — belongs to it whenever it is not empty, so every row is one
        run (checked here against the matrix itself).
        """
        covered = self.incidence.astype(bool)
        k = self.n_sectors
        count = covered.sum(axis=1)
        # the first covered sector of a run: covered, with its clockwise neighbour not
        starts = covered & ~np.roll(covered, 1, axis=1)
        first = np.where(count == k, 0, np.argmax(starts, axis=1))
        rebuilt = np.zeros_like(covered)
        for i in np.flatnonzero(count):
            rebuilt[i, (first[i] + np.arange(count[i])) % k] = True
        if not np.array_equal(rebuilt, covered):
            raise RuntimeError("ActiveWindow: an enlarged cell covers more than one run "
                               "of sectors")
        runs = (first.astype(np.int64), count.astype(np.int64))
        for array in runs:
            array.setflags(write=False)
        return runs

    @cached_property
    def all_free(self) -> np.ndarray:
        """A binary histogram with every sector free: H^b before the first decision."""
        free = np.zeros(self.n_sectors, dtype=bool)
        free.setflags(write=False)
        return free

    @property
    def radius_m(self) -> float:
        """Radius of the active region, d_max · resolution (m)."""
        return d_max_cells(self.size) * self.resolution

    def matches(self, size: int, n_sectors: int, resolution: float, r_obs: float) -> bool:
        """True when the tables were built for these parameters."""
        return (self.size, self.n_sectors) == (size, n_sectors) and math.isclose(
            self.resolution, resolution) and math.isclose(self.r_obs, r_obs)


def cell_magnitudes(window: np.ndarray, threshold: int, table: ActiveWindow) -> np.ndarray:
    """Eq. 4.4: m_{i,j} = c*²·(a − b·d²) for a ``(w_s, w_s)`` window of certainty counts.

    Only cells at or above the occupancy ``threshold`` count (c* = c if c ≥ threshold,
    else 0); cells outside the circle d ≤ d_max and the vehicle's own cell give 0.
    """
    c = window.astype(float)
    c_star = np.where(c >= threshold, c, 0.0)
    return np.asarray(c_star * c_star * table.factor)


def polar_density(magnitudes: np.ndarray, table: ActiveWindow) -> np.ndarray:
    """Eq. 4.5: h_k = Σ m_{i,j} over the cells whose direction β lies in sector k; (K,)."""
    return np.bincount(table.sector.ravel(), weights=magnitudes.ravel(),
                       minlength=table.n_sectors)


def smoothed_density(density: np.ndarray, l: int) -> np.ndarray:  # noqa: E741 (thesis)
    """Eq. 4.6: h'_k = (h_{k−l+1} + 2h_{k−l+2} + … + l·h_k + … + 2h_{k+l−2} + h_{k+l−1}) / (2l+1).

    Weights fall by one per sector from l at the centre (the thesis prints the end
    terms as h_{k−l} and h_{k+1}, which contradicts its centre weight l; this is the
    reading of the original VFH paper). Circular in k: sector K−1 neighbours sector 0.
    The divisor is 2l + 1 as printed, so a single-sector spike h keeps l·h/(2l+1) at its
    centre.
    """
    if l < 1:
        raise ValueError(f"smoothing l must be >= 1, got {l!r}")
    h = np.asarray(density, dtype=float)
    out = l * h
    for i in range(1, l):
        out = out + (l - i) * (np.roll(h, i) + np.roll(h, -i))
    return out / (2 * l + 1)


def primary_histogram(magnitudes: np.ndarray, table: ActiveWindow) -> np.ndarray:
    """Eq. 4.10–4.11: H^p_k = Σ m_{i,j}·h'_{i,j} with the enlarged cells; shape (K,).

    One matrix product of the occupied cells' magnitudes with the incidence table: the
    magnitudes are whole numbers and the table 0 or 1, so every sum is exact, whatever
    order the BLAS library adds in.
    """
    m = magnitudes.ravel()
    nz = np.flatnonzero(m)
    return np.asarray(m[nz] @ table.incidence[nz])  # exact in any order


def binary_histogram(primary: np.ndarray, tau_low: float, tau_high: float,
                     previous: np.ndarray | None = None) -> np.ndarray:
    """Eq. 4.13: blocked (True) above τ_high, free below τ_low, else the previous state.

    ``previous`` is the binary histogram of the last decision (None = all free, the
    state after a reset). Returns a new boolean array of shape (K,).
    """
    if tau_low > tau_high:
        raise ValueError(f"tau_low must be <= tau_high, got {tau_low!r} > {tau_high!r}")
    h = np.asarray(primary, dtype=float)
    state = np.zeros(h.shape, bool) if previous is None else np.asarray(previous, bool)
    return np.where(h > tau_high, True, np.where(h < tau_low, False, state))


def turning_centres(heading: float, r_t: float) -> tuple[tuple[float, float],
                                                          tuple[float, float]]:
    """Eq. 4.14: offsets (m) of the right and left turning-circle centres from the vehicle.

    Map frame (x east, y north, yaw CCW): the right centre lies at heading − 90°, the
    left at heading + 90°. The thesis's Δy signs are those of image coordinates (y
    down); the geometry, not the signs, is implemented here.
    """
    s, c = detmath.sin(heading), detmath.cos(heading)
    return (r_t * s, -r_t * c), (-r_t * s, r_t * c)


def turn_limits(obstacle_dx: np.ndarray, obstacle_dy: np.ndarray, heading: float,
                r_t: float, r_obs: float) -> tuple[float, float]:
    """Eq. 4.15–4.17: how far (rad) the vehicle can turn left and right at radius r_t.

    Returns ``(left_span, right_span)`` in [0, π]: the limit angles of the thesis are
    φ_l = θ + left_span and φ_r = θ − right_span. Both start at φ_b = θ + π (spans π).
    A cell left of the heading (β − θ ∈ [0, π]) whose distance to the left centre
    satisfies d_l² < (r_t + r_obs)² — the squared form of 4.16 (the thesis prints the
    right-hand side unsquared) — moves φ_l to β if that is nearer the heading; likewise
    on the right with 4.17. A cell straight ahead (or behind) counts for both sides. Offsets:
    the occupied cells' positions relative to the vehicle (m, map frame).
    """
    dx = np.asarray(obstacle_dx, float).ravel()
    dy = np.asarray(obstacle_dy, float).ravel()
    if dx.size == 0:
        return math.pi, math.pi
    (rx, ry), (lx, ly) = turning_centres(heading, r_t)
    reach = (r_t + r_obs) * (r_t + r_obs)
    beta = detmath.atan2_array(dy, dx)
    ccw = np.atleast_1d(angle_diff(beta, heading))      # in (−π, π]; behind gives +π
    cw = np.atleast_1d(angle_diff(heading, beta))
    left = (ccw >= 0) & ((lx - dx) * (lx - dx) + (ly - dy) * (ly - dy) < reach)  # eq. 4.16
    right = (cw >= 0) & ((rx - dx) * (rx - dx) + (ry - dy) * (ry - dy) < reach)  # 4.17
    left_span = float(np.min(ccw[left], initial=math.pi))
    right_span = float(np.min(cw[right], initial=math.pi))
    return left_span, right_span


def masked_histogram(binary: np.ndarray, heading: float, left_span: float,
                     right_span: float) -> np.ndarray:
    """Eq. 4.18: free (False) only where H^b is free and kα lies in [φ_r, θ] ∪ [θ, φ_l].

    ``left_span`` and ``right_span`` (rad) come from ``turn_limits``. Directions beyond a
    limit angle cannot be reached on the turning circle at the current speed and are
    blocked (True) whatever the binary histogram says.
    """
    b = np.asarray(binary, bool)
    directions = np.arange(b.size) * sector_width(b.size)
    ccw = angle_diff(directions, heading)                # in (−π, π]
    cw = angle_diff(heading, directions)
    eps = 1e-9
    reachable = (((ccw >= 0) & (ccw <= left_span + eps))
                 | ((cw >= 0) & (cw <= right_span + eps)))
    return np.asarray(b | ~reachable)


def openings(free: np.ndarray) -> list[tuple[int, int]]:
    """Circular runs of free sectors as ``(start, length)``, start = the clockwise-most.

    A run crossing sector 0 is one opening (e.g. sectors 70, 71, 0, 1 of 72 give
    ``(70, 4)``). All free gives one opening ``(0, K)``; none free gives ``[]``.
    """
    f = np.asarray(free, bool).tolist()
    n = len(f)
    if all(f):
        return [(0, n)]
    if not any(f):
        return []
    first_blocked = f.index(False)
    runs: list[tuple[int, int]] = []
    start, length = -1, 0
    for step in range(1, n + 1):            # once round, ending on first_blocked
        k = (first_blocked + step) % n
        if f[k]:
            if start < 0:
                start, length = k, 0
            length += 1
        elif start >= 0:
            runs.append((start, length))
            start = -1
    return runs


def candidate_directions(free: np.ndarray, target_sector: float, s_max: int) -> list[float]:
    """Candidate directions (float sectors, in [0, K)) from the openings of ``free``.

    * narrow opening (< s_max sectors): its centre;
    * wide opening (≥ s_max sectors): c_r = k_r + s_max/2 and c_l = k_l − s_max/2, one
      near each border (as VFH+ places them), plus the target direction k_t if it lies
      inside the opening (the thesis's rule); an opening without borders (every sector
      free) gives the target direction only.

    The borders k_r, k_l are the opening's angular edges (half a sector outside its
    first and last free sector), so an opening of exactly s_max sectors gives its centre
    twice (kept once), continuous with the narrow rule.
    Duplicates (within 1e-9 sector) are dropped.
    """
    f = np.asarray(free, bool)
    n = f.size
    kt = float(target_sector) % n
    out: list[float] = []
    for start, length in openings(f):
        last = start + length - 1
        if length == n:
            out.append(kt)
            continue
        if length < s_max:
            out.append((start + (length - 1) / 2) % n)
            continue
        out.append((start - 0.5 + s_max / 2) % n)   # c_r
        out.append((last + 0.5 - s_max / 2) % n)    # c_l
        # target inside [start − ½, last + ½] (the opening's angular extent), circularly
        if (kt - (start - 0.5)) % n <= length:
            out.append(kt)
    unique: list[float] = []
    for c in out:
        if all(sector_delta(c, u, n) > 1e-9 for u in unique):
            unique.append(c)
    return unique
