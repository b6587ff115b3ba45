"""Sonar model of the LV-MaxSonar-EZ4, geometry: the beam and its echoes (thesis §2.2).

* **Beam** (§2.2): it expands with a half-angle of 30° from the centre line until it is
  2 ft (0.6096 m) wide, then stays 2 ft wide out to 20 ft (6.096 m); the minimum range is
  6 in. An obstacle anywhere inside this region elicits a return.
* **Echo**: the sonar reports the *nearest* obstacle anywhere inside the beam, not the
  obstacle along one ray (:func:`nearest_echo`): the exact distance to the nearest point
  of any solid square of the truth world that meets the beam.

Noise and the three mounts are in ``sensing.array``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from sonarnav import detmath
from sonarnav.config import SonarConfig
from sonarnav.sensing.kernels import nearest_echo2
from sonarnav.world.surface import Surface

_SLACK_M = 1e-9   # added to search radii so rounding never drops a square
TOUCH_M = 1e-9    # a sensor this close to a solid square touches it (reads 0)


@dataclass(frozen=True)
class Beam:
    """Effective beam of one sonar (thesis §2.2).

    Parameters
    ----------
    half_angle : float
        Half-angle (rad) of the expanding cone near the sensor.
    max_width_m : float
        Full width (m) at which the cone stops expanding; the beam keeps this width.
    min_range_m, max_range_m : float
        Range limits (m) of the sensor.
    """

    half_angle: float
    max_width_m: float
    min_range_m: float
    max_range_m: float

    def __post_init__(self) -> None:
        if not 0 < self.half_angle < math.pi / 2:
            raise ValueError(f"Beam half_angle must be in (0, π/2) rad, got {self.half_angle!r}")
        if not (math.isfinite(self.max_width_m) and self.max_width_m > 0):
            raise ValueError(f"Beam max_width_m must be a positive number of metres, "
                             f"got {self.max_width_m!r}")
        if not 0 < self.min_range_m < self.max_range_m < math.inf:
            raise ValueError("Beam ranges must satisfy 0 < min_range_m < max_range_m < inf, "
                             f"got {self.min_range_m!r} and {self.max_range_m!r}")

    @cached_property
    def _shape(self) -> _BeamShape:
        """Derived constants of the beam (computed once): see :class:`_BeamShape`."""
        return _BeamShape.of(self)

    @cached_property
    def _kernel_shape(self) -> tuple[np.ndarray, np.ndarray]:
        """``_shape`` as the kernel takes it: ``(tan_a, cos_a, sin_a, half_w, shoulder,
        cone, far, slack)`` and the stretches, float64 arrays."""
        shape = self._shape
        return np.array([*shape[:7], _SLACK_M]), np.array(shape.stretches)

    @classmethod
    def from_config(cls, config: SonarConfig) -> Beam:
        """The beam described by a :class:`~sonarnav.config.SonarConfig`."""
        return cls(config.half_angle, config.max_width_m, config.min_range_m,
                   config.max_range_m)

    @property
    def max_half_width_m(self) -> float:
        """Lateral half-width (m) of the constant-width part of the beam."""
        return 0.5 * self.max_width_m

    def half_width(self, r):
        """Lateral half-width (m) of the beam at forward distance ``r`` (m).

        ``min(r·tan(half_angle), max_width_m / 2)``; 0 for ``r <= 0``. Scalar or array.
        """
        r = np.clip(np.asarray(r, dtype=float), 0.0, None)
        out = np.minimum(r * detmath.tan(self.half_angle), self.max_half_width_m)
        if np.ndim(out) == 0:
            return float(out)
        return out

    def outline(self, reach_m: float, n: int = 24) -> np.ndarray:
        """Outline of the beam out to ``reach_m`` (m), shape ``(2·n, 2)``, in the sensor's
        frame (x along the beam axis, y to its left, m): the left edge outwards, then the
        right edge back to the sensor (a closed polygon)."""
        f = np.linspace(0.0, reach_m, n)
        w = self.half_width(f)
        return np.concatenate([np.stack([f, w], 1), np.stack([f[::-1], -w[::-1]], 1)])

    def contains(self, dx, dy, heading: float, max_range: float | None = None):
        """Which points lie inside the beam, and how far they are.

        Parameters
        ----------
        dx, dy : float or ndarray, shape (...)
            Point positions relative to the sensor (m), ``map`` frame (broadcastable).
        heading : float
            Direction of the beam axis (rad, ``map`` frame).
        max_range : float, optional
            Range limit (m); defaults to ``max_range_m``.

        Returns
        -------
        mask : bool ndarray, shape (...)
            Forward distance ``f > 0``, ``|lateral| <= half_width(f)`` and ``rho <= max_range``.
        rho : float ndarray, shape (...)
            Euclidean distance (m) from the sensor.
        """
        limit = self.max_range_m if max_range is None else max_range
        dx = np.asarray(dx, dtype=float)
        dy = np.asarray(dy, dtype=float)
        c, s = detmath.cos(heading), detmath.sin(heading)
        forward = dx * c + dy * s
        lateral = dy * c - dx * s
        rho = detmath.hypot_array(dx, dy)
        half = np.minimum(forward * detmath.tan(self.half_angle), self.max_half_width_m)
        mask = (forward > 0) & (np.abs(lateral) <= half) & (rho <= limit)
        return mask, rho


class _BeamShape(NamedTuple):
    """Constants of a beam used by :func:`nearest_echo` (m, rad)."""

    tan_a: float
    cos_a: float
    sin_a: float
    half_w: float
    shoulder: float            # forward distance where the cone reaches full width
    cone: float                # length of a cone edge (to the shoulder, or to max range)
    far: float                 # max range
    stretches: tuple[float, ...]  # forward distances ending the stretches searched in turn

    @classmethod
    def of(cls, beam: Beam) -> _BeamShape:
        a = beam.half_angle
        half_w = beam.max_half_width_m
        far = beam.max_range_m
        shoulder = half_w / detmath.tan(a)
        ends = [e for e in (min(shoulder, 1.0), 1.5, 3.0) if e < far]
        return cls(detmath.tan(a), detmath.cos(a), detmath.sin(a), half_w, shoulder,
                   min(detmath.hypot(shoulder, half_w), far), far, (*ends, far))

    def rays(self, c: float, s: float) -> list[tuple[float, float, float, float, float, float]]:
        """The edges of the beam along ``(c, s)``, relative to the sensor.

        ``(ox, oy, ux, uy, length, f0)``: origin, unit direction and length (m) of each
        edge; ``f0`` is 0 for the two cone edges (from the apex) and the shoulder's
        forward distance for the two straight edges.
        """
        rays = []
        for side in (1.0, -1.0):
            rays.append((0.0, 0.0, self.cos_a * c - side * self.sin_a * s,
                         self.cos_a * s + side * self.sin_a * c, self.cone, 0.0))
            if self.shoulder < self.far:
                rays.append((self.shoulder * c - side * self.half_w * s,
                             self.shoulder * s + side * self.half_w * c,
                             c, s, self.far - self.shoulder, self.shoulder))
        return rays


def nearest_echo(surface, x: float, y: float, heading: float, beam: Beam) -> float:
    """Distance (m) to the nearest point of an obstacle anywhere inside the beam (exact).

    The compiled kernel ``sensing.kernels.nearest_echo2``, which gives the same bits as
    the formula-by-formula :func:`nearest_echo_reference` (what this function computes
    is described there).
    """
    squares = _as_surface(surface)
    if squares.solid_at(x, y, TOUCH_M):
        return 0.0
    constants, stretches = beam._kernel_shape
    b = squares.buckets
    best2 = nearest_echo2(x, y, detmath.cos(heading), detmath.sin(heading), constants, stretches,
                          squares.half, b.params, b.start, b.xs, b.ys)
    far = beam.max_range_m
    return math.sqrt(best2) if best2 <= far * far else math.inf


def nearest_echo_reference(surface, x: float, y: float, heading: float,
                           beam: Beam) -> float:
    """Distance (m) to the nearest point of an obstacle anywhere inside the beam (exact):
    the reference implementation (k-d tree queries and Python loops), the oracle of
    :func:`nearest_echo`.

    Parameters
    ----------
    surface : Surface, scipy.spatial.cKDTree or ndarray, shape (N, 2)
        The obstacles: a world's ``World.surface`` (solid squares), or obstacle points
        (m, ``map`` frame) as a tree or an array, taken as squares of side 0.
    x, y : float
        Sensor position (m).
    heading : float
        Beam axis (rad, ``map`` frame).
    beam : Beam

    Returns
    -------
    float
        ``min |q − sensor|`` over the points ``q`` of every square that lie in the beam
        (:meth:`Beam.contains`: forward distance > 0, ``|lateral| <= half_width``,
        distance <= ``max_range_m``), to rounding; ``math.inf`` if no square meets the
        beam. A sensor in or on a solid square (an occupied cell or the outside of the
        map, or within ``TOUCH_M`` = 1 nm of one: where the world's clearance is 0)
        reads 0 whatever its heading (``noisy_range`` then reports ``min_range_m``).
        Points and squares without a grid have no inside: a sensor on a point or in a
        square reads 0 through the distance itself.

    Notes
    -----
    Let ``K`` be the beam without its range limit (closed). For one square ``Q`` the
    nearest point ``q*`` of ``Q ∩ K`` is the nearest point of ``Q`` itself when that
    lies in ``K``; otherwise it lies on the boundary of ``K`` (the two cone edges from
    the apex to the shoulders where the beam reaches full width, then the two straight
    edges), where the distance grows along each edge, so it is where the first edge
    enters ``Q``. The range limit is a disc about the apex: ``Q`` contributes iff
    ``|q*| <= max_range_m``. The squares come from one tree query per stretch of the
    beam, nearest stretch first, stopping once the nearest echo so far is closer than
    the next stretch; a square is examined only if its centre lies within half a
    diagonal of the beam and its nearest point is closer than the echo so far.
    """
    squares = _as_surface(surface)
    if squares.solid_at(x, y, TOUCH_M):
        return 0.0
    shape = beam._shape
    c, s = detmath.cos(heading), detmath.sin(heading)
    best2 = math.inf    # squared distance of the nearest echo so far
    near = 0.0
    for end in shape.stretches:
        best2, pending = _scan_stretch(squares, x, y, c, s, shape, near, end, best2)
        if pending:
            best2 = _edge_echo(sorted(pending), squares.half, c, s, shape, best2)
        if best2 <= end * end:
            break
        near = end
    return math.sqrt(best2) if best2 <= shape.far * shape.far else math.inf


def _scan_stretch(squares: Surface, x: float, y: float, c: float, s: float,
                  shape: _BeamShape, near: float, end: float,
                  best2: float) -> tuple[float, list[tuple[float, float, float]]]:
    """The squares near the stretch ``near``–``end`` (m) of the beam: the squared echo
    distance so far (updated where a square's nearest point lies in the beam) and the
    squares whose nearest point lies outside it, as ``(d², dx, dy)`` for ``_edge_echo``."""
    tan_a, half_w, half = shape.tan_a, shape.half_w, squares.half
    diag = half * math.sqrt(2.0)
    diag_cone = diag / shape.cos_a
    xs, ys = squares.xs, squares.ys
    mid = 0.5 * (near + end)
    radius = detmath.hypot(0.5 * (end - near), min(end * tan_a, half_w)) + diag + _SLACK_M
    pending = []
    for i in squares.tree.query_ball_point((x + mid * c, y + mid * s), radius,
                                           return_sorted=False):
        dx = xs[i] - x
        dy = ys[i] - y
        forward = dx * c + dy * s
        if forward < -diag:
            continue
        lateral = dy * c - dx * s
        if lateral < 0.0:
            lateral = -lateral
        if lateral > half_w + diag or lateral > forward * tan_a + diag_cone:
            continue              # the centre is farther than diag from the beam
        # nearest point of the square to the sensor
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
            pending.append((d2, dx, dy))
    return best2, pending


def _edge_echo(pending: list[tuple[float, float, float]], half: float, c: float, s: float,
               shape: _BeamShape, best2: float) -> float:
    """Least squared echo distance of squares whose nearest point is outside the beam.

    ``pending`` holds ``(d2, dx, dy)`` sorted by ``d2``, the squared distance of the
    square's nearest point (a lower bound of its echo); ``dx, dy`` its centre relative
    to the sensor (m). The echo of such a square is where an edge of the beam enters it.
    """
    rays = shape.rays(c, s)
    half_w = shape.half_w
    for d2, dx, dy in pending:
        if d2 >= best2:
            break
        box = (dx - half, dx + half, dy - half, dy + half)
        for ox, oy, ux, uy, length, offset in rays:
            t = _ray_entry(ox, oy, ux, uy, length, box)
            if t < math.inf:
                # along a cone edge the distance is t; along a straight edge from the
                # shoulder it is hypot(shoulder + t, half_w)
                along = offset + t
                r2 = t * t if offset == 0.0 else along * along + half_w * half_w
                if r2 < best2:
                    best2 = r2
    return best2


def _as_surface(surface) -> Surface:
    if isinstance(surface, Surface):
        return surface
    if isinstance(surface, cKDTree):
        return Surface(surface.data, 0.0, tree=surface)
    points = np.asarray(surface, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError("nearest_echo: surface must be a Surface, a cKDTree or an (N, 2) "
                         f"array of points, got an array of shape {points.shape}")
    return Surface(points, 0.0)


def _ray_entry(ox: float, oy: float, ux: float, uy: float, length: float,
               box: tuple[float, float, float, float]) -> float:
    """Parameter (m) where the segment ``o + t·u``, 0 <= t <= length, enters the box.

    ``box`` is ``(x0, x1, y0, y1)``; ``math.inf`` if the segment misses it.
    """
    t0, t1 = 0.0, length
    for o, u, lo, hi in ((ox, ux, box[0], box[1]), (oy, uy, box[2], box[3])):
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
            return math.inf
    return t0 if t0 <= t1 else math.inf
