"""Compiled kernels of the certainty grid (``sonarnav.jit``): one reading's votes and
de-votes, cell by cell, and a missed echo's de-votes that stop behind occupied cells;
the reference is ``CertaintyGrid.update_reference``.

Each kernel also stamps the change-tracking tiles its beam's box of cells overlaps
(``stamp_tiles``): ``TILE`` × ``TILE`` cells, ``stamps[ty, tx]`` the number of the last
reading that may have changed a cell of tile ``(tx, ty)``. A layer that keeps state
derived from the map (the route of ``vfh-star-global``) reads only the tiles stamped
since it last looked (``mapping.tracking``); the thesis's planners never read them, and
the stamps cost a few writes per reading."""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.jit import kernel

TILE_SHIFT = 4                # change-tracking tiles of 2**TILE_SHIFT cells a side
TILE = 1 << TILE_SHIFT


@kernel
def stamp_tiles(stamps, ix0: int, ix1: int, iy0: int, iy1: int, seq: int) -> None:
    """Write ``seq`` into every tile of ``stamps[ty, tx]`` that the cells ``ix0 … ix1``,
    ``iy0 … iy1`` (inclusive, inside the grid) overlap; nothing when the box is empty."""
    if ix0 > ix1 or iy0 > iy1:
        return
    for ty in range(iy0 >> TILE_SHIFT, (iy1 >> TILE_SHIFT) + 1):
        for tx in range(ix0 >> TILE_SHIFT, (ix1 >> TILE_SHIFT) + 1):
            stamps[ty, tx] = seq


@kernel
def beam_block(grid, x: float, y: float, c: float, s: float, half_w: float,
               limit: float) -> tuple[int, int, int, int]:
    """The cells ``ix0 … ix1``, ``iy0 … iy1`` (inclusive, clipped to the grid) of the
    bounding box of a beam from ``(x, y)`` (m) along ``(c, s)``, ``half_w`` (m) at full
    width, cut at ``limit`` (m): ``CertaintyGrid._beam_block``'s box, same arithmetic."""
    ox, oy, res = grid[0], grid[1], grid[2]
    width, height = int(grid[3]), int(grid[4])
    x_lo = x + min(0.0, limit * c) - half_w * abs(s)
    x_hi = x + max(0.0, limit * c) + half_w * abs(s)
    y_lo = y + min(0.0, limit * s) - half_w * abs(c)
    y_hi = y + max(0.0, limit * s) + half_w * abs(c)
    ix0 = max(math.ceil((x_lo - ox) / res - 0.5), 0)
    ix1 = min(math.floor((x_hi - ox) / res - 0.5), width - 1)
    iy0 = max(math.ceil((y_lo - oy) / res - 0.5), 0)
    iy1 = min(math.floor((y_hi - oy) / res - 0.5), height - 1)
    return ix0, ix1, iy0, iy1


@kernel
def beam_rho(grid, ix: int, iy: int, x: float, y: float, c: float, s: float, tan_a: float,
             half_w: float, limit: float) -> float:
    """Distance (m) from the sensor at ``(x, y)`` to the centre of cell ``(ix, iy)`` when
    the centre lies in the beam (``Beam.contains``: forward > 0, |lateral| <= the beam's
    half width there, rho <= ``limit``), else −1; the arithmetic of ``Beam.contains``."""
    dx = grid[0] + (ix + 0.5) * grid[2] - x
    dy = grid[1] + (iy + 0.5) * grid[2] - y
    forward = dx * c + dy * s
    if not forward > 0:
        return -1.0
    lateral = dy * c - dx * s
    if not abs(lateral) <= min(forward * tan_a, half_w):
        return -1.0
    rho = detmath.hypot(dx, dy)
    return rho if rho <= limit else -1.0


@kernel
def vote_reading(counts, explored, echoed, grid, x: float, y: float, c: float, s: float,
                 tan_a: float, half_w: float, limit: float, r: float, vote_up: int,
                 vote_down: int, c_max: int, stamps, seq: int) -> None:
    """Apply one reading in place (``CertaintyGrid.update``, §3.1–3.2).

    ``grid`` = (origin_x, origin_y, resolution, width, height); the sensor at ``(x, y)``
    (m) looks along ``(c, s)``; the beam (``tan_a``, full-width half ``half_w`` m) is cut
    at ``limit`` (m). A return at ``r`` (m) votes ``vote_up`` on the arc
    ``rho >= r − h/2`` and de-votes ``vote_down`` in front of it; ``r`` = nan (no return)
    de-votes every beam cell by ``vote_down`` (0: marks them explored only). Counts are
    clamped to ``[0, c_max]``. The cells, their centres and the beam test are those of
    ``CertaintyGrid._beam_block`` and ``Beam.contains``, in the same arithmetic. The
    tiles of the box are stamped ``seq`` (``stamp_tiles``).
    """
    ix0, ix1, iy0, iy1 = beam_block(grid, x, y, c, s, half_w, limit)
    stamp_tiles(stamps, ix0, ix1, iy0, iy1, seq)
    hit = not math.isnan(r)
    arc_from = r - 0.5 * grid[2]
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            rho = beam_rho(grid, ix, iy, x, y, c, s, tan_a, half_w, limit)
            if rho < 0:
                continue
            explored[iy, ix] = True
            if hit and rho >= arc_from:
                echoed[iy, ix] = True
                delta = vote_up
            else:
                delta = -vote_down
            value = counts[iy, ix] + delta
            counts[iy, ix] = min(max(value, 0), c_max)


@kernel
def hidden(counts, grid, x: float, y: float, ix: int, iy: int, threshold: int) -> bool:
    """True when an occupied cell (count >= ``threshold``) other than ``(ix, iy)`` lies on
    the line from the sensor at ``(x, y)`` (m) to the centre of cell ``(ix, iy)``: the
    cell is hidden behind it. The line is sampled every half cell, the sensor's end
    included and the cell's centre excluded."""
    ox, oy, res = grid[0], grid[1], grid[2]
    width, height = int(grid[3]), int(grid[4])
    dx = ox + (ix + 0.5) * res - x
    dy = oy + (iy + 0.5) * res - y
    n = max(1, math.ceil(detmath.hypot(dx, dy) / (0.5 * res)))
    for k in range(n):
        jx = math.floor((x + k / n * dx - ox) / res)
        jy = math.floor((y + k / n * dy - oy) / res)
        if (jx == ix and jy == iy) or jx < 0 or jy < 0 or jx >= width or jy >= height:
            continue
        if counts[jy, jx] >= threshold:
            return True
    return False


@kernel
def devote_miss_unhidden(counts, explored, echoed, grid, x: float, y: float, c: float,
                         s: float, tan_a: float, half_w: float, limit: float, vote_down: int,
                         threshold: int, stamps, seq: int) -> None:
    """A reading with no return (``grid.miss_shadow``): mark every beam cell out to
    ``limit`` (m) explored and de-vote by ``vote_down`` those a return has voted before
    (``echoed``) that no occupied cell hides from the sensor (``hidden``, judged on the
    counts before this reading). The first occupied cell on a line of sight is de-voted,
    the cells behind it are not, and cells no return ever voted keep their count: a lost
    echo clears an arc smeared across a door, but does not declare the room behind a
    wall free. The tiles of the box are stamped ``seq`` (``stamp_tiles``)."""
    ix0, ix1, iy0, iy1 = beam_block(grid, x, y, c, s, half_w, limit)
    if ix0 > ix1 or iy0 > iy1:
        return
    stamp_tiles(stamps, ix0, ix1, iy0, iy1, seq)
    free = np.zeros((iy1 - iy0 + 1, ix1 - ix0 + 1), dtype=np.bool_)
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            if beam_rho(grid, ix, iy, x, y, c, s, tan_a, half_w, limit) < 0:
                continue
            explored[iy, ix] = True
            free[iy - iy0, ix - ix0] = (echoed[iy, ix]
                                        and not hidden(counts, grid, x, y, ix, iy, threshold))
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            if free[iy - iy0, ix - ix0]:
                counts[iy, ix] = max(counts[iy, ix] - vote_down, 0)
