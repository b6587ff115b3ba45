"""Arc carving: vote only the part of a return arc that other beams have not seen free.

The thesis votes every cell on a return's range arc (§3.1–3.2). A 2 ft wide beam that
grazes a door jamb or a thin post votes the whole arc, so one echo from the jamb marks
cells across the doorway, and a 0.1 m post becomes an arc about 0.6 m wide. Yet only one
cell of the arc needs to hold an obstacle to explain the echo, while every cell in front
of a return's arc is free (the beam saw past it). Arc carving (after Silver, Morales,
Rekleitis, Lisien and Choset, "Arc carving: obtaining accurate, low latency maps from
ultrasonic range sensors", ICRA 2004) keeps only the part of an arc that is not
contradicted by such free space.

``grid.model = "carving"`` keeps the thesis's counts, clamp and threshold, and changes
only what a return does to its arc. Two counts per cell (uint8, saturating at 255):
``free_seen``, the returns whose beam covered the cell *in front of* their arc (a beam
without a return de-votes as in the thesis's model but does not count: a missed echo
says nothing certain about free space), and ``arc_seen``, the returns that voted it. A
cell is *carved* when

    free_seen >= carve_free   and   carve_ratio · free_seen >= arc_seen,

that is, it was seen free at least ``carve_free`` times and at least once for every
``carve_ratio`` votes. The second test keeps a wall a wall: range noise and a few per
cent of spurious long returns sweep a true wall cell free now and then, far less often
than once in eight of the returns that vote it; a smeared doorway cell is swept free by
every return seen through the door. One reading at range ``r`` on a grid of cell side
``h``:

1. *free sweep*: every beam cell with ``rho < r − h/2`` loses ``vote_down``; ``free_seen``
   grows by one;
2. *carved arc*: every arc cell (``rho >= r − h/2``) that is not carved gains ``vote_up``
   and ``arc_seen`` grows by one; a carved arc cell is left as it is (the rest of the arc
   explains the echo), so only free sweeps lower it;
3. if the whole arc is carved the map cannot explain the echo (a spurious return, or a
   map that is wrong): the reading votes the whole arc, as the thesis does (``arc_seen``
   grows), so that an obstacle the map lost is found again;
4. no return (``nan``): every beam cell out to the maximum range loses ``vote_down`` with
   ``devote_on_miss``, as in the thesis's model; ``free_seen`` is unchanged;
5. counts are clamped to ``[0, c_max]``.

``free_seen`` and ``arc_seen`` are the whole of the extra state; ``counts``, ``explored``
and ``echoed`` mean what they mean for the thesis's voting, so the planners read the map
unchanged.

Two variants were measured and not adopted (README, "Arc carving"): de-voting a carved
arc cell instead of leaving it (taking back the votes it had before it was seen free)
and counting missed echoes as free sweeps opened more doors in the map, but let the
surface cells of walls seen at a slant erode, and VFH* collided on the random courses.

``carve_reading`` is the compiled kernel; ``carve_reference`` the NumPy formula by formula
over the beam's block of cells (``CertaintyGrid._beam_block``), its oracle.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav.jit import kernel
from sonarnav.mapping.kernels import beam_block, beam_rho, stamp_tiles

SEEN_MAX = 255  # free_seen and arc_seen are uint8


@kernel
def carve_reading(counts, explored, echoed, free_seen, arc_seen, grid, x: float, y: float,
                  c: float, s: float, tan_a: float, half_w: float, limit: float, r: float,
                  vote_up: int, vote_down: int, c_max: int, carve_free: int,
                  carve_ratio: int, stamps, seq: int) -> None:
    """Apply one reading in place with arc carving (module docstring, steps 1–5).

    The arguments are those of ``mapping.kernels.vote_reading`` plus ``free_seen`` and
    ``arc_seen`` (uint8 ``[iy, ix]``), ``carve_free`` and ``carve_ratio``; the cells,
    their centres and the beam test are the same, in the same arithmetic. Two passes over
    the beam: the first asks whether any arc cell is not carved, the second votes and
    de-votes (a reading's free sweep never touches its own arc, so the order of the cells
    does not matter). The tiles of the box are stamped ``seq``
    (``mapping.kernels.stamp_tiles``).
    """
    ix0, ix1, iy0, iy1 = beam_block(grid, x, y, c, s, half_w, limit)
    stamp_tiles(stamps, ix0, ix1, iy0, iy1, seq)
    hit = not math.isnan(r)
    arc_from = r - 0.5 * grid[2]
    any_open = False
    if hit:
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                rho = beam_rho(grid, ix, iy, x, y, c, s, tan_a, half_w, limit)
                if rho >= 0 and rho >= arc_from:       # a beam cell on the arc
                    f = int(free_seen[iy, ix])
                    if not (f >= carve_free and carve_ratio * f >= int(arc_seen[iy, ix])):
                        any_open = True
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            rho = beam_rho(grid, ix, iy, x, y, c, s, tan_a, half_w, limit)
            if rho < 0:
                continue
            explored[iy, ix] = True
            if hit and rho >= arc_from:
                echoed[iy, ix] = True
                f = int(free_seen[iy, ix])
                if any_open and f >= carve_free and carve_ratio * f >= int(arc_seen[iy, ix]):
                    continue       # carved: left as it is
                delta = vote_up
                if arc_seen[iy, ix] < SEEN_MAX:
                    arc_seen[iy, ix] += 1
            else:
                delta = -vote_down
                if hit and free_seen[iy, ix] < SEEN_MAX:
                    free_seen[iy, ix] += 1
            value = counts[iy, ix] + delta
            counts[iy, ix] = min(max(value, 0), c_max)


def carved(free_seen: np.ndarray, arc_seen: np.ndarray, carve_free: int,
           carve_ratio: int) -> np.ndarray:
    """Which cells are carved (bool, same shape): ``free_seen >= carve_free`` and
    ``carve_ratio · free_seen >= arc_seen`` (module docstring)."""
    free = free_seen.astype(np.int64)
    return (free >= carve_free) & (carve_ratio * free >= arc_seen)


def carve_reference(counts: np.ndarray, explored: np.ndarray, echoed: np.ndarray,
                    free_seen: np.ndarray, arc_seen: np.ndarray, block, r: float,
                    half: float, vote_up: int, vote_down: int, c_max: int, carve_free: int,
                    carve_ratio: int) -> None:
    """:func:`carve_reading` in NumPy over one beam block, formula by formula.

    ``block`` = ``(rows, cols, mask, rho)`` of ``CertaintyGrid._beam_block`` for the
    beam cut at ``r + half`` (a return at ``r`` m) or at the maximum range (``r`` nan);
    ``half`` = h/2 (m). With ``r`` nan, ``vote_down`` is the de-vote of a miss (0 when
    ``devote_on_miss`` is off). Arrays are updated in place.
    """
    rows, cols, mask, rho = block
    explored[rows, cols] |= mask
    free = free_seen[rows, cols]  # views
    votes = arc_seen[rows, cols]
    if math.isnan(r):
        delta = mask * np.int16(-vote_down)
    else:
        arc = mask & (rho >= r - half)
        front = mask & ~arc
        echoed[rows, cols] |= arc
        cut = arc & carved(free, votes, carve_free, carve_ratio)
        if np.array_equal(cut, arc):
            cut = np.zeros_like(arc)   # the whole arc is carved: vote it all (step 3)
        voted = arc & ~cut
        delta = (voted * np.int16(vote_up)
                 - front * np.int16(vote_down)).astype(np.int16)
        votes += (voted & (votes < SEEN_MAX)).astype(np.uint8)
        free += (front & (free < SEEN_MAX)).astype(np.uint8)
    sub = counts[rows, cols]  # a view: the update is in place
    sub += delta
    np.maximum(sub, 0, out=sub)
    np.minimum(sub, c_max, out=sub)
