"""Voting, de-voting, export and map quality of the certainty grid (thesis chapter 3)."""

import math

import numpy as np
import pytest
from PIL import Image

from sonarnav.config import Config, GridConfig, SonarConfig
from sonarnav.geometry import GridGeometry
from sonarnav.mapping.certainty import CertaintyGrid, MapQuality, map_quality
from sonarnav.sensing.sonar import Beam
from sonarnav.types import Reading

# Small hand-drawn case: 0.1 m cells, sensor at the centre of cell (ix=0, iy=5),
# pointing +x. Cell (i, 5 + j) has its centre at (0.1 i, 0.1 j) from the sensor.
SMALL = GridGeometry(0.0, 0.0, 0.1, 30, 11)
SENSOR = (0.05, 0.55)


def reading(range_m, x=SENSOR[0], y=SENSOR[1], heading=0.0):
    return Reading(0.0, "forward", x, y, heading, range_m)


def cells(spec):
    """{(iy, ix)} from {j: (i_first, i_last)} relative to the sensor cell (0, 5)."""
    return {(5 + j, i) for j, (lo, hi) in spec.items() for i in range(lo, hi + 1)}


# Beam cells on SMALL out to 1 m: |0.1 j| <= min(0.1 i · tan30°, 0.3048) gives
# j = 0 from i = 1, |j| = 1 from i = 2 (0.2·tan30° = 0.115), |j| = 2 from i = 4
# (0.231), |j| = 3 from i = 6 (0.3048 >= 0.3); |j| = 4 never (0.4 > 0.3048).
# Return at r = 1.0 m: the arc |rho − 1| <= 0.05, i.e. i² + j² in [90.25, 110.25],
# is i = 10 for every |j| <= 3; in front (i² + j² < 90.25) is i <= 9.
ARC = cells({j: (10, 10) for j in range(-3, 4)})
FRONT = cells({0: (1, 9), 1: (2, 9), -1: (2, 9), 2: (4, 9), -2: (4, 9),
               3: (6, 9), -3: (6, 9)})


def as_set(iy, ix):
    return set(zip(iy.tolist(), ix.tolist(), strict=True))


def test_hand_drawn_vote_and_devote():
    assert len(ARC) == 7 and len(FRONT) == 45
    grid = CertaintyGrid(SMALL)
    grid.update(reading(1.0))
    got_up = as_set(*np.nonzero(grid.counts == 10))
    got_down = as_set(*np.nonzero(grid.counts == 8))
    assert got_up == ARC
    assert got_down == FRONT
    assert int((grid.counts == 9).sum()) == SMALL.width * SMALL.height - 52


def test_beam_cells_hand_drawn():
    grid = CertaintyGrid(SMALL)
    iy, ix, rho = grid.beam_cells(*SENSOR, 0.0, 1.05)
    assert as_set(iy, ix) == ARC | FRONT
    x, y = SMALL.cell_to_world(ix, iy)
    np.testing.assert_allclose(rho, np.hypot(x - SENSOR[0], y - SENSOR[1]))


@pytest.mark.parametrize("n, arc, front", [(1, 10, 8), (3, 12, 6), (9, 18, 0), (15, 20, 0)])
def test_identical_readings_give_exact_counts_and_clamp(n, arc, front):
    grid = CertaintyGrid(SMALL)
    for _ in range(n):
        grid.update(reading(1.0))
    for iy, ix in ARC:
        assert grid.counts[iy, ix] == arc
    for iy, ix in FRONT:
        assert grid.counts[iy, ix] == front


def test_vote_increments_from_config():
    grid = CertaintyGrid(SMALL, GridConfig(vote_up=4, vote_down=2))
    grid.update(reading(1.0))
    grid.update(reading(1.0))
    grid.update(reading(1.0))
    assert {grid.counts[c] for c in ARC} == {20}   # 9 + 12 clamped at c_max
    assert {grid.counts[c] for c in FRONT} == {3}  # 9 − 6


def test_no_return_devotes_to_max_range():
    geometry = GridGeometry(0.0, 0.0, 0.1, 70, 11)
    grid = CertaintyGrid(geometry)
    grid.update(reading(math.nan))
    row = grid.counts[5]
    # centres at 0.1·i from the sensor: i = 1 … 60 lie within 6.096 m
    assert row[0] == 9 and row[61] == 9
    assert np.all(row[1:61] == 8)
    assert int((grid.counts > 9).sum()) == 0
    kept = CertaintyGrid(geometry, GridConfig(devote_on_miss=False))
    kept.update(reading(math.nan))
    assert np.all(kept.counts == 9)


@pytest.mark.parametrize("update", ["update", "update_reference"])
def test_a_miss_with_miss_shadow_stops_behind_occupied_cells(update):
    """A wall across the beam at i = 10 (|j| <= 3, count 15) with a hole at j = 0, every
    cell voted by some return before (``echoed``). A miss de-votes the cells in front of
    the wall and the wall itself (each the first occupied cell on its own line of sight)
    by one, and the line through the hole (j = 0) out to max range. Just behind the wall
    (i = 11 … 15) every line of sight to |j| >= 1 crosses a wall cell — at column 10 it
    is at least 0.95·0.1/(0.1·15) > 0.05 m, half a cell, off the hole's row — so those
    cells keep their count. Cells no return has voted keep theirs too."""
    geometry = GridGeometry(0.0, 0.0, 0.1, 70, 11)
    grid = CertaintyGrid(geometry, GridConfig(miss_shadow=True))
    wall = [(5 + j, 10) for j in range(-3, 4) if j != 0]
    for c in wall:
        grid.counts[c] = 15
    never = (5, 30)                        # on the line through the hole, never echoed
    grid.echoed[:] = True
    grid.echoed[never] = False
    getattr(grid, update)(reading(math.nan))
    assert {grid.counts[c] for c in FRONT} == {8}
    assert {grid.counts[c] for c in wall} == {14}
    through = grid.counts[5, 10:61]
    assert through[30 - 10] == 9 and np.all(np.delete(through, 30 - 10) == 8)
    assert grid.counts[5, 61] == 9                      # beyond max range
    behind = [(5 + j, i) for i in range(11, 16) for j in (-3, -2, -1, 1, 2, 3)]
    assert all(grid.explored[c] for c in behind)
    assert {grid.counts[c] for c in behind} == {9}
    plain = CertaintyGrid(geometry)
    for c in wall:
        plain.counts[c] = 15
    plain.update(reading(math.nan))
    assert {plain.counts[c] for c in behind} == {8}      # without it: through the wall


def test_update_rejects_bad_range():
    grid = CertaintyGrid(SMALL)
    for bad in (math.inf, -0.5):
        with pytest.raises(ValueError, match="range_m"):
            grid.update(reading(bad))


@pytest.mark.parametrize("x, y", [(1.0, 1.0), (-0.4, 2.0), (4.9, 0.1)])
def test_beam_cells_equals_brute_force(x, y):
    geometry = GridGeometry(-1.0, -0.5, 0.15, 40, 30)
    grid = CertaintyGrid(geometry)
    ix_all, iy_all = np.meshgrid(np.arange(geometry.width), np.arange(geometry.height))
    cx, cy = geometry.cell_to_world(ix_all, iy_all)
    for heading in np.linspace(-math.pi, math.pi, 13):
        mask, _ = grid.beam.contains(cx - x, cy - y, heading, 4.0)
        iy, ix, _ = grid.beam_cells(x, y, heading, 4.0)
        assert as_set(iy, ix) == as_set(iy_all[mask], ix_all[mask])


def test_beam_cells_outside_the_grid_is_empty():
    grid = CertaintyGrid(SMALL)
    iy, ix, rho = grid.beam_cells(-1.0, 0.5, math.pi, 6.0)
    assert len(iy) == len(ix) == len(rho) == 0
    grid.update(reading(2.0, x=-1.0, y=0.5, heading=math.pi))
    assert np.all(grid.counts == 9)


def test_for_world_covers_bounds_plus_margin():
    class World:
        bounds = (0.0, 0.0, 10.0, 5.0)

    config = Config(grid=GridConfig(cell_m=0.15, margin_m=1.0),
                    sonar=SonarConfig(max_range_m=4.0))
    grid = CertaintyGrid.for_world(World(), config)
    g = grid.geometry
    assert (g.origin_x, g.origin_y, g.resolution) == (-1.0, -1.0, 0.15)
    assert (g.width, g.height) == (80, 47)     # ceil(12/0.15), ceil(7/0.15)
    assert grid.beam == Beam.from_config(config.sonar)
    assert grid.config is config.grid
    assert np.all(grid.counts == config.grid.initial)


def test_to_image_colours():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 5, 1))
    grid.counts[0] = [0, 8, 9, 10, 20]
    assert grid.to_image().tolist() == [[255, 255, 128, 0, 0]]
    assert grid.to_image().dtype == np.uint8


def test_save_png_north_up(tmp_path):
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 3, 2))
    grid.counts[0, 0] = 20      # bottom-left cell occupied
    grid.counts[1, 2] = 0       # top-right cell free
    path = grid.save_png(tmp_path / "map.png")
    pixels = np.asarray(Image.open(path))
    assert pixels.tolist() == [[128, 128, 255], [0, 128, 128]]


def test_save_ros_map_round_trip(tmp_path):
    from sonarnav.world.mapio import read_ros_map

    geometry = GridGeometry(-1.5, 2.0, 0.15, 4, 3)
    grid = CertaintyGrid(geometry)
    grid.counts[...] = np.arange(12).reshape(3, 4) + 7   # 7 … 18
    grid.counts[0, 0] = 20
    grid.counts[2, 3] = 0
    yaml_path = grid.save_ros_map(tmp_path / "cert.yaml")
    ros = read_ros_map(yaml_path)
    assert ros.meta["mode"] == "raw"
    assert ros.geometry == geometry
    np.testing.assert_array_equal(ros.occupancy, np.rint(grid.counts * 5.0))
    assert ros.occupancy[0, 0] == 100 and ros.occupancy[2, 3] == 0
    assert CertaintyGrid.counts_path(yaml_path) == tmp_path / "cert.counts.npy"
    loaded = CertaintyGrid.load_ros_map(yaml_path)
    np.testing.assert_array_equal(loaded.counts, grid.counts)
    assert loaded.counts.dtype == np.int16
    # without the counts file the pixels give them back too (5 % per vote at c_max 20)
    CertaintyGrid.counts_path(yaml_path).unlink()
    np.testing.assert_array_equal(CertaintyGrid.load_ros_map(yaml_path).counts, grid.counts)


def test_map_quality_hand_case():
    # 10 × 10 cells of 1 m; truth is a wall in column ix = 5; one sensor position at
    # (2.5, 2.5). Wall cell centres (5.5, iy + 0.5) are within 3.5 m of it for
    # 9 + (iy − 2)² <= 12.25, i.e. iy = 1, 2, 3.
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 10, 10))
    truth = np.column_stack([np.full(40, 5.6), np.linspace(0.05, 9.95, 40)])
    grid.counts[1, 5] = 15    # on the wall: correct, and within one cell of iy = 0, 1, 2
    grid.counts[8, 1] = 12    # far from the wall: wrong
    quality = map_quality(grid, truth, np.array([[2.5, 2.5]]), near_m=3.5)
    assert quality == MapQuality(precision=0.5, recall=pytest.approx(2 / 3), n_marked=2,
                                 n_boundary=3)
    grid.counts[3, 6] = 10    # beside the wall (one cell off): correct, covers iy = 3
    quality = map_quality(grid, truth, np.array([[2.5, 2.5]]), near_m=3.5)
    assert (quality.precision, quality.recall) == (pytest.approx(2 / 3), 1.0)


def test_map_quality_empty_cases():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 4))
    truth = np.array([[1.5, 1.5]])
    quality = map_quality(grid, truth, np.array([[0.5, 0.5]]))
    assert math.isnan(quality.precision) and quality.recall == 0.0
    assert quality.n_boundary == 1 and quality.n_marked == 0
    assert math.isnan(map_quality(grid, truth, np.empty((0, 2))).recall)
    with pytest.raises(ValueError, match="truth_points"):
        map_quality(grid, np.zeros((3, 3)), np.empty((0, 2)))
