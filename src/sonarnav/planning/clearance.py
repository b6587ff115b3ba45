"""Where the mapped obstacles are, seen from the vehicle: the occupied cells' offsets
(``obstacle_offsets``) and the free distance along a direction (``free_distance``, and
over the active window, ``window_free_distance``). The turning mask (4.15), the brake and
the VFH* search trigger use them.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.geometry import Pose
from sonarnav.planning import kernels
from sonarnav.planning.histogram import ActiveWindow


def obstacle_offsets(window: np.ndarray, threshold: int, table: ActiveWindow,
                     pose: Pose, geometry) -> tuple[np.ndarray, np.ndarray]:
    """Positions (m) of the window's occupied cells relative to the vehicle, map frame.

    Every cell of the ``w_s × w_s`` window at or above ``threshold`` except the vehicle's
    own cell, measured from the vehicle's true position (not its cell centre), as the
    turning-circle test (4.15) and the path-blocked test of VFH* need.
    """
    return cell_offsets(window >= threshold, table, pose, geometry)


def cell_offsets(mask: np.ndarray, table: ActiveWindow, pose: Pose,
                 geometry) -> tuple[np.ndarray, np.ndarray]:
    """Positions (m, map frame) relative to the vehicle of the window cells where the
    ``(w_s, w_s)`` boolean ``mask`` is True, except the vehicle's own cell."""
    selected = mask.copy()
    half = table.size // 2
    selected[half, half] = False
    ix, iy = geometry.world_to_cell(pose.x, pose.y)
    cx, cy = geometry.cell_to_world(ix, iy)
    return table.dx[selected] + (cx - pose.x), table.dy[selected] + (cy - pose.y)


def free_distance(dx: np.ndarray, dy: np.ndarray, heading: float, radius: float) -> float:
    """Distance (m) the vehicle can fly along ``heading`` before its centre comes within
    ``radius`` of an occupied cell; ``math.inf`` when no cell's disc crosses the line.

    For a cell ``along`` the line and ``across`` from it (|across| < radius) the centre
    enters the cell's disc after ``along − √(radius² − across²)`` (negative: already
    inside, and the cell is ahead). ``dx``, ``dy`` are the cells' offsets from the vehicle
    (m), e.g. ``obstacle_offsets``.
    """
    ux, uy = detmath.cos(heading), detmath.sin(heading)
    along = np.asarray(dx) * ux + np.asarray(dy) * uy
    across = np.abs(np.asarray(dy) * ux - np.asarray(dx) * uy)
    crossing = (along > 0) & (across < radius)
    if not crossing.any():
        return math.inf
    return float(np.min(along[crossing]
                        - np.sqrt(radius * radius - across[crossing] * across[crossing])))


def window_free_distance(grid, table: ActiveWindow, pose: Pose, heading: float,
                         radius: float, *, unknown_blocks: bool = False) -> float:
    """``free_distance`` along ``heading`` (rad) over the occupied cells of the active
    window around ``pose`` (and, with ``unknown_blocks``, the cells not yet declared
    free), from the vehicle's true position; compiled, the same bits as
    :func:`window_free_distance_reference`."""
    undeclared_from = max(grid.config.initial, 1) if unknown_blocks else -1
    return kernels.window_free_distance(
        grid.counts, grid.explored, grid.echoed, grid._grid_params, pose.x, pose.y,
        table.size, grid.threshold, undeclared_from, heading, radius, radius * radius, table.dx,
        table.dy)


def window_free_distance_reference(grid, table: ActiveWindow, pose: Pose, heading: float,
                                   radius: float, *, unknown_blocks: bool = False) -> float:
    """:func:`window_free_distance` from the window arrays with NumPy (the oracle)."""
    blocking = grid.window(pose.x, pose.y, table.size) >= grid.threshold
    if unknown_blocks:
        blocking |= grid.undeclared_window(pose.x, pose.y, table.size)
    dx, dy = cell_offsets(blocking, table, pose, grid.geometry)
    return free_distance(dx, dy, heading, radius)
