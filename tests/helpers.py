"""Small builders shared by the tests."""

import math

import numpy as np
from hypothesis import strategies as st

from sonarnav.geometry import GridGeometry
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning import Observation
from sonarnav.types import VehicleState
from sonarnav.world import World

RES = 0.15                            # cell side (m) of the planner tests' grids
CENTRE = 40                           # the vehicle's cell (CENTRE, CENTRE) of an 80 × 80 grid
XY = (CENTRE + 0.5) * RES             # the centre of that cell: 6.075 m


def observe(grid, pose, goal, *, speed: float = 0.0, t_s: float = 0.0,
            period_s: float = 0.2, goal_tolerance_m: float = 0.3) -> Observation:
    """The observation of a vehicle at ``pose`` flying at ``speed`` (m/s) towards ``goal``."""
    return Observation(grid, VehicleState(pose.x, pose.y, pose.yaw, speed), goal, t_s,
                       period_s, goal_tolerance_m)


def open_grid(cells: int = 80, resolution: float = RES) -> CertaintyGrid:
    """A ``cells × cells`` grid from (0, 0), explored and declared free everywhere (c = 0)."""
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, resolution, cells, cells))
    grid.counts[:] = 0
    grid.explored[:] = True
    return grid


def drawn_map(width_m: float, height_m: float, resolution: float, walls=(), *,
              declared=None, config=None) -> CertaintyGrid:
    """A ``width_m`` × ``height_m`` map from (0, 0): the rectangles ``walls`` ((x0, y0, x1,
    y1) m) occupied, echoed and explored; the cells within the rectangles ``declared``
    declared free (every cell when None), the rest undeclared. ``config``: the
    ``GridConfig`` (the default one if None)."""
    w, h = round(width_m / resolution), round(height_m / resolution)
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, resolution, w, h), config)

    def cells(x0, y0, x1, y1):
        return (slice(round(y0 / resolution), round(y1 / resolution)),
                slice(round(x0 / resolution), round(x1 / resolution)))

    grid.explored[:] = declared is None
    for rect in declared or ():
        grid.explored[cells(*rect)] = True
    grid.counts[:] = np.where(grid.explored, 0, grid.config.initial)
    for rect in walls:
        grid.counts[cells(*rect)] = grid.config.c_max
        grid.explored[cells(*rect)] = grid.echoed[cells(*rect)] = True
    grid.touch()
    return grid


def goal_at(bearing_deg: float, distance: float = 5.0, origin=(XY, XY)) -> tuple[float, float]:
    """The point ``distance`` (m) from ``origin`` in the map-frame direction ``bearing_deg``."""
    b = math.radians(bearing_deg)
    return origin[0] + distance * math.cos(b), origin[1] + distance * math.sin(b)


@st.composite
def small_worlds(draw, max_cells: int = 12, max_density: float = 0.6):
    """Random truth worlds of up to ``max_cells`` × ``max_cells`` cells: random cell side,
    origin and obstacle density (at most ``max_density``)."""
    res = draw(st.sampled_from([0.05, 0.1, 0.25, 1.0]))
    width = draw(st.integers(1, max_cells))
    height = draw(st.integers(1, max_cells))
    origin = draw(st.tuples(st.floats(-3, 3), st.floats(-3, 3)))
    density = draw(st.floats(0.0, max_density))
    seed = draw(st.integers(0, 2**32 - 1))
    occupied = np.random.default_rng(seed).random((height, width)) < density
    return World(occupied, GridGeometry(origin[0], origin[1], res, width, height))


def solid_squares(world):
    """Centres (N, 2) of all occupied cells of ``world`` and of a one-cell ring around the
    map: every solid square, for brute-force oracles."""
    g = world.geometry
    padded = np.pad(world.occupied, 1, constant_values=True)
    iy, ix = np.nonzero(padded)
    return np.column_stack([g.origin_x + (ix - 0.5) * g.resolution,
                            g.origin_y + (iy - 0.5) * g.resolution])
