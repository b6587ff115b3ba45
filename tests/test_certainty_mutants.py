"""Certainty grid cases written from the mutation run's survivors (docs/mutation.md).

Every expected value is counted by hand on grids small enough to draw, or comes from a
brute-force scan of every cell with ``Beam.contains``; none is read back from the code
under test.
"""

import math
import warnings

import numpy as np
import pytest

from sonarnav.config import GridConfig
from sonarnav.geometry import GridGeometry
from sonarnav.mapping.certainty import CertaintyGrid, MapQuality, map_quality
from sonarnav.sensing.sonar import Beam
from sonarnav.types import Reading
from sonarnav.world.mapio import write_ros_map

# The hand-drawn case of tests/test_certainty.py: 0.1 m cells, sensor at the centre of
# cell (ix=0, iy=5) looking +x; cell (i, 5 + j) is at (0.1 i, 0.1 j) from the sensor.
SMALL = GridGeometry(0.0, 0.0, 0.1, 30, 11)
SENSOR = (0.05, 0.55)


def reading(range_m, x=SENSOR[0], y=SENSOR[1], heading=0.0):
    return Reading(0.0, "forward", x, y, heading, range_m)


def cells(spec, shift=0):
    """{(iy, ix)} from {j: (i_first, i_last)} relative to the sensor cell (shift, 5)."""
    return {(5 + j, shift + i) for j, (lo, hi) in spec.items() for i in range(lo, hi + 1)}


def as_set(mask):
    return set(zip(*(a.tolist() for a in np.nonzero(mask)), strict=True))


# Return at 1.0 m (see test_certainty.py): arc i = 10 for |j| <= 3, in front i <= 9.
ARC_1 = cells({j: (10, 10) for j in range(-3, 4)})
FRONT_1 = cells({0: (1, 9), 1: (2, 9), -1: (2, 9), 2: (4, 9), -2: (4, 9),
                 3: (6, 9), -3: (6, 9)})
# Return at 0.5 m: arc |rho − 0.5| <= 0.05, i.e. i² + j² in [20.25, 30.25], inside the
# beam: i = 5 for |j| <= 2 (25, 26, 29); |j| = 3 needs i >= 6 (45: beyond). In front,
# i² + j² < 20.25: j = 0 for i = 1..4, |j| = 1 for i = 2..4, |j| = 2 for i = 4 (20).
ARC_05 = cells({j: (5, 5) for j in range(-2, 3)})
FRONT_05 = cells({0: (1, 4), 1: (2, 4), -1: (2, 4), 2: (4, 4), -2: (4, 4)})


# --- explored and echoed accumulate over readings ----------------------------------

def test_a_later_reading_does_not_clear_what_an_earlier_one_explored():
    grid = CertaintyGrid(SMALL)
    grid.update(reading(1.0))
    assert as_set(grid.explored) == ARC_1 | FRONT_1
    # the same reading from 0.5 m further on: its box starts at ix = 5, where the
    # first beam's cells (i = 5 … 10) lie partly outside the second beam
    grid.update(reading(1.0, x=SENSOR[0] + 0.5))
    shifted = {(iy, ix + 5) for iy, ix in ARC_1 | FRONT_1}
    assert as_set(grid.explored) == ARC_1 | FRONT_1 | shifted
    assert grid.explored[5, 5]    # in the first beam; the second sensor's own cell


def test_a_reading_without_return_adds_to_explored():
    grid = CertaintyGrid(SMALL)
    grid.update(reading(1.0))
    grid.update(reading(math.nan, x=SENSOR[0] + 0.5))
    second = CertaintyGrid(SMALL)
    second.update(reading(math.nan, x=SENSOR[0] + 0.5))
    assert as_set(grid.explored) == ARC_1 | FRONT_1 | as_set(second.explored)
    assert grid.explored[5, 5] and not second.explored[5, 5]


def test_echoed_keeps_every_arc():
    grid = CertaintyGrid(SMALL)
    grid.update(reading(0.5))
    assert as_set(grid.echoed) == ARC_05
    assert as_set(grid.explored) == ARC_05 | FRONT_05
    grid.update(reading(1.0))     # its beam passes through the first arc
    assert as_set(grid.echoed) == ARC_05 | ARC_1
    # counts: the first arc is voted up then de-voted, the second voted once
    assert {int(grid.counts[c]) for c in ARC_05} == {9}
    assert {int(grid.counts[c]) for c in ARC_1} == {10}


def test_both_edges_of_the_arc_are_voted():
    # 0.25 m cells and a sensor at a cell centre: cell centres lie at exact multiples of
    # 0.25 m ahead. A return at 1.125 m has its arc |rho − 1.125| <= 0.125 from 1.0 m
    # (cell i = 4) to 1.25 m (i = 5), both edges included.
    geometry = GridGeometry(0.0, 0.0, 0.25, 10, 5)
    grid = CertaintyGrid(geometry)
    grid.update(reading(1.125, x=0.125, y=0.625))
    row = grid.counts[2].tolist()
    assert row[:7] == [9, 8, 8, 8, 10, 10, 9]


def test_a_zero_range_is_a_valid_reading():
    grid = CertaintyGrid(SMALL)
    grid.update(reading(0.0))     # no cell centre within 0.05 m ahead: nothing changes
    assert np.all(grid.counts == 9) and not grid.explored.any()


# --- undeclared_window ---------------------------------------------------------------

def test_undeclared_window_of_a_fresh_grid_and_beyond_its_edges():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 3))
    # centred on cell (0, 0): the window's left column and bottom row lie outside
    got = grid.undeclared_window(0.5, 0.5, 3)
    assert got.dtype == bool
    assert got.tolist() == [[False, False, False],
                            [False, True, True],
                            [False, True, True]]


def test_undeclared_window_after_a_return():
    grid = CertaintyGrid(SMALL)
    grid.update(reading(1.0))
    # 21 × 21 window centred on the cell (ix=10, iy=5): window[j + 10, i] is the cell
    # (ix = i, iy = 5 + j) for |j| <= 5 (rows 0..4 and 16..20 are beyond the grid)
    window = grid.undeclared_window(1.05, 0.55, 21)
    expected = np.zeros((21, 21), dtype=bool)
    for j in range(-5, 6):
        for i in range(21):
            cell = (5 + j, i)
            expected[j + 10, i] = cell not in FRONT_1   # unexplored or on the arc (10)
    np.testing.assert_array_equal(window, expected)
    iy, ix = next(iter(ARC_1))
    grid.counts[iy, ix] = 9          # still at initial: not declared
    assert grid.undeclared_window(1.05, 0.55, 21)[iy - 5 + 10, ix]
    grid.counts[iy, ix] = 8          # below initial: declared free
    assert not grid.undeclared_window(1.05, 0.55, 21)[iy - 5 + 10, ix]
    grid.counts[next(iter(FRONT_1))] = 15   # de-voted, never echoed: stays declared
    iy, ix = next(iter(FRONT_1))
    assert not grid.undeclared_window(1.05, 0.55, 21)[iy - 5 + 10, ix]


def test_undeclared_window_with_initial_zero_uses_one_vote():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 3, 1), GridConfig(initial=0))
    grid.explored[0] = True
    grid.echoed[0] = [True, True, False]
    grid.counts[0] = [1, 0, 5]
    assert grid.undeclared_window(1.5, 0.5, 3)[1].tolist() == [True, False, False]


# --- beam cells and their bounding box -------------------------------------------------

def test_the_indices_of_an_empty_beam_index_the_grid():
    grid = CertaintyGrid(SMALL)
    iy, ix, rho = grid.beam_cells(-1.0, 0.5, math.pi, 6.0)
    assert iy.dtype.kind == ix.dtype.kind == "i"
    assert grid.counts[iy, ix].size == 0 and rho.size == 0


def test_a_beam_box_one_column_or_one_row_wide():
    # Sensor 0.25 m beside the last column (centre 0.45 m) of a 0.1 m grid, looking
    # along it: the box holds that column only. Cell (iy, 4) is at lateral 0.25 m and
    # forward 0.1·iy; in the beam when 0.1·iy·tan 30° >= 0.25 (iy >= 5) and within
    # 1 m when 0.0625 + 0.01·iy² <= 1 (iy <= 9).
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.1, 5, 20))
    iy, ix, _ = grid.beam_cells(0.7, 0.05, math.pi / 2, 1.0)
    assert set(zip(iy.tolist(), ix.tolist(), strict=True)) == {(k, 4) for k in range(5, 10)}
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.1, 20, 5))
    iy, ix, _ = grid.beam_cells(0.05, 0.7, 0.0, 1.0)
    assert set(zip(iy.tolist(), ix.tolist(), strict=True)) == {(4, k) for k in range(5, 10)}


@pytest.mark.parametrize("geometry", [GridGeometry(2.0, 1.0, 1.25, 12, 10),
                                      GridGeometry(0.7, 0.4, 0.3, 40, 30)])
def test_beam_cells_equal_brute_force_on_grids_away_from_the_origin(geometry):
    # coarse cells (> 1 m) and a positive origin: a box computed with the wrong scale
    # or origin sign drops cells that a scan of every cell finds
    grid = CertaintyGrid(geometry, beam=Beam(math.radians(30), 2.5, 0.1, 6.0))
    ix_all, iy_all = np.meshgrid(np.arange(geometry.width), np.arange(geometry.height))
    cx, cy = geometry.cell_to_world(ix_all, iy_all)
    x_min, x_max, y_min, y_max = geometry.extent
    rng = np.random.default_rng(3)
    for x, y in zip(rng.uniform(x_min - 1, x_max + 1, 12),
                    rng.uniform(y_min - 1, y_max + 1, 12), strict=True):
        for heading in np.linspace(-math.pi, math.pi, 16, endpoint=False) + 0.1:
            mask, _ = grid.beam.contains(cx - x, cy - y, heading, 5.0)
            iy, ix, _ = grid.beam_cells(x, y, heading, 5.0)
            assert set(zip(iy.tolist(), ix.tolist(), strict=True)) == set(
                zip(iy_all[mask].tolist(), ix_all[mask].tolist(), strict=True))


# --- load_ros_map -----------------------------------------------------------------------

def test_load_ros_map_passes_config_and_beam_on(tmp_path):
    geometry = GridGeometry(0.0, 0.0, 0.5, 3, 2)
    CertaintyGrid(geometry).save_ros_map(tmp_path / "m.yaml")
    config = GridConfig(c_max=40, threshold=30, initial=20)
    beam = Beam(0.3, 0.5, 0.2, 4.0)
    grid = CertaintyGrid.load_ros_map(tmp_path / "m.yaml", config, beam)
    assert grid.config is config and grid.beam is beam
    default = CertaintyGrid.load_ros_map(tmp_path / "m.yaml")
    assert default.config == GridConfig() and default.beam == CertaintyGrid(geometry).beam


def test_load_ros_map_without_counts_file_reads_the_pixels(tmp_path):
    # raw pixels (occupancy in percent, > 100 unknown), c_max 20: c = rint(p / 5)
    geometry = GridGeometry(0.0, 0.0, 1.0, 6, 1)
    pixels = np.array([[0, 53, 100, 255, 45, 47]], dtype=np.uint8)
    write_ros_map(tmp_path / "m.yaml", pixels, geometry, mode="raw")
    grid = CertaintyGrid.load_ros_map(tmp_path / "m.yaml")
    # 53/5 = 10.6 -> 11; unknown -> initial 9; 45/5 = 9; 47/5 = 9.4 -> 9
    assert grid.counts.tolist() == [[0, 11, 20, 9, 9, 9]]
    assert grid.counts.dtype == np.int16
    # the file tells only what differs from initial
    assert grid.explored.tolist() == [[True, True, True, False, False, False]]
    assert grid.echoed.tolist() == [[False, True, True, False, False, False]]
    small = CertaintyGrid.load_ros_map(tmp_path / "m.yaml", GridConfig(c_max=10,
                                                                       threshold=5,
                                                                       initial=4))
    # c = rint(p / 10): 0, 5.3 -> 5, 10, unknown -> 4, 4.5 -> 4 (to even), 4.7 -> 5
    assert small.counts.tolist() == [[0, 5, 10, 4, 4, 5]]


def test_load_ros_map_clips_the_counts_file(tmp_path):
    geometry = GridGeometry(0.0, 0.0, 1.0, 4, 1)
    grid = CertaintyGrid(geometry)
    grid.counts[0] = [0, 9, 12, 20]
    yaml_path = grid.save_ros_map(tmp_path / "m.yaml")
    np.save(CertaintyGrid.counts_path(yaml_path), np.array([[-3, 9, 12, 25]], np.int16))
    loaded = CertaintyGrid.load_ros_map(yaml_path)
    assert loaded.counts.tolist() == [[0, 9, 12, 20]]
    assert loaded.explored.tolist() == [[True, False, True, True]]
    assert loaded.echoed.tolist() == [[False, False, True, True]]
    lower = CertaintyGrid.load_ros_map(yaml_path, GridConfig(c_max=15, threshold=10,
                                                             initial=9))
    assert lower.counts.tolist() == [[0, 9, 12, 15]]


def test_load_ros_map_rejects_counts_of_another_shape(tmp_path):
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 2))
    yaml_path = grid.save_ros_map(tmp_path / "m.yaml")
    counts_file = CertaintyGrid.counts_path(yaml_path)
    np.save(counts_file, np.zeros((2, 3), np.int16))
    message = (f"{counts_file}: counts of shape (2, 3) do not match the map {yaml_path} "
               f"of shape (2, 4)")
    with pytest.raises(ValueError, match=f"^{re_escape(message)}$"):
        CertaintyGrid.load_ros_map(yaml_path)


def re_escape(text):
    import re
    return re.escape(text)


# --- map_quality ------------------------------------------------------------------------

def quality(grid, truth, sensors, **kw):
    return map_quality(grid, np.asarray(truth, float), np.asarray(sensors, float), **kw)


def test_map_quality_precision_counts_the_8_neighbourhood():
    # 7 × 7 cells of 1 m, every cell occupied, one truth point in cell (3, 3): the
    # cells within one cell of it (3 × 3 = 9) are correct.
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 7, 7))
    grid.counts[...] = 15
    q = quality(grid, [[3.5, 3.5]], [[3.2, 3.4]], near_m=1.0)
    assert q == MapQuality(precision=9 / 49, recall=1.0, n_marked=49, n_boundary=1)


@pytest.mark.parametrize("cell, recall", [((4, 4), 1.0), ((2, 4), 1.0), ((3, 2), 1.0),
                                          ((5, 5), 0.0), ((3, 5), 0.0), ((1, 3), 0.0),
                                          ((5, 2), 0.0)])
def test_map_quality_recall_counts_the_8_neighbourhood(cell, recall):
    # one truth cell (3, 3); one occupied cell: a hit when it is one of the 8 neighbours
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 7, 7))
    grid.counts[cell] = 12
    q = quality(grid, [[3.5, 3.5]], [[3.5, 3.5 + 0.5]], near_m=1.0)
    assert (q.recall, q.n_boundary, q.precision) == (recall, 1, recall)


# 3 columns × 4 rows of 1 m, every cell occupied (12); one truth point each. A point
# in the ring of cells just outside the grid counts towards the precision of the edge
# cells beside it; a point two cells out counts for nothing.
@pytest.mark.parametrize("point, n_near, n_boundary", [
    ((1.5, 1.5), 9, 1), ((0.5, 0.5), 4, 1), ((2.5, 3.5), 4, 1),
    ((-0.5, 1.5), 3, 0), ((-1.5, 1.5), 0, 0), ((3.5, 1.5), 3, 0), ((4.5, 1.5), 0, 0),
    ((1.5, -0.5), 3, 0), ((1.5, -1.5), 0, 0), ((1.5, 4.5), 3, 0), ((1.5, 5.5), 0, 0),
    ((-0.5, -0.5), 1, 0), ((3.5, 4.5), 1, 0), ((-0.5, 4.5), 1, 0), ((3.5, -0.5), 1, 0),
    ((-1.5, -1.5), 0, 0), ((4.5, 5.5), 0, 0), ((-0.5, 5.5), 0, 0), ((4.5, -0.5), 0, 0),
    ((1.5, -7.5), 0, 0), ((-7.5, 1.5), 0, 0), ((9.5, 1.5), 0, 0), ((1.5, 9.5), 0, 0),
])
def test_map_quality_truth_at_and_beyond_the_grid_edge(point, n_near, n_boundary):
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 3, 4))
    grid.counts[...] = 10
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = quality(grid, [point], [[1.5, 2.0]], near_m=10.0)
    assert (q.precision, q.n_marked, q.n_boundary) == (n_near / 12, 12, n_boundary)
    if n_boundary:
        assert q.recall == 1.0
    else:
        assert math.isnan(q.recall)


def test_map_quality_boundary_cells_at_the_corners():
    # truth in the corner cells (0, 0) and (2, 3) and in the ring beside (2, 3); one
    # occupied cell (1, 1): it hits (0, 0) (diagonal) but not (2, 3) (two rows up)
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 3, 4))
    grid.counts[1, 1] = 14
    q = quality(grid, [[0.5, 0.5], [2.5, 3.5], [3.5, 3.5]], [[1.5, 2.0]], near_m=10.0)
    assert q == MapQuality(precision=1.0, recall=0.5, n_marked=1, n_boundary=2)
    grid.counts[1, 1] = 0
    grid.counts[3, 2] = 14          # the top-right corner itself
    q = quality(grid, [[0.5, 0.5], [2.5, 3.5], [3.5, 3.5]], [[1.5, 2.0]], near_m=10.0)
    assert q == MapQuality(precision=1.0, recall=0.5, n_marked=1, n_boundary=2)


def test_map_quality_default_near_is_three_metres():
    # one boundary cell, centre (5.5, 0.5): 3.5 m from (2.0, 0.5), 2.8 m from (2.7, 0.5)
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 8, 2))
    truth = np.array([[5.5, 0.5]])
    assert map_quality(grid, truth, np.array([[2.0, 0.5]])).n_boundary == 0
    assert map_quality(grid, truth, np.array([[2.7, 0.5]])).n_boundary == 1


def test_map_quality_of_an_empty_map_is_nan_without_warnings():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 4))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = map_quality(grid, [], [])
        far = map_quality(grid, [[1.5, 1.5]], [[20.0, 20.0]], near_m=1.0)
    assert math.isnan(q.precision) and math.isnan(q.recall)
    assert (q.n_marked, q.n_boundary) == (0, 0)
    assert math.isnan(far.precision) and math.isnan(far.recall) and far.n_boundary == 0


@pytest.mark.parametrize("near_m", [-0.5, math.nan, math.inf, -math.inf])
def test_map_quality_rejects_a_bad_near_distance(near_m):
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 4))
    message = f"map_quality: near_m must be a distance >= 0 m, got {near_m!r}"
    with pytest.raises(ValueError, match=f"^{re_escape(message)}$"):
        map_quality(grid, [[1.5, 1.5]], [[0.5, 0.5]], near_m=near_m)


def test_map_quality_accepts_near_zero_and_small_distances():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 4))
    grid.counts[1, 1] = 12
    q = map_quality(grid, [[1.5, 1.5]], [[1.5, 1.7]], near_m=0.5)
    assert (q.n_boundary, q.recall) == (1, 1.0)
    assert map_quality(grid, [[1.5, 1.5]], [[1.5, 1.5]], near_m=0.0).n_marked == 1


def test_map_quality_counts_a_boundary_cell_exactly_near_m_away():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 4))
    grid.counts[1, 1] = 12
    # the cell centre (1.5, 1.5) is exactly 1.0 m from the sensor, and 0 m in the second
    assert map_quality(grid, [[1.5, 1.5]], [[1.5, 2.5]], near_m=1.0).n_boundary == 1
    assert map_quality(grid, [[1.5, 1.5]], [[1.5, 1.5]], near_m=0.0).n_boundary == 1


@pytest.mark.parametrize("name, truth, sensors, shape", [
    ("sensor_xy", [[1.5, 1.5]], [[0.0, 0.0, 0.0]], "(1, 3)"),
    ("sensor_xy", [[1.5, 1.5]], [1.5, 1.5], "(2,)"),
    ("truth_points", [1.5, 1.5], [[0.5, 0.5]], "(2,)"),
    ("truth_points", [[1.5, 1.5, 0.0]], [[0.5, 0.5]], "(1, 3)"),
])
def test_map_quality_names_the_bad_argument(name, truth, sensors, shape):
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 4))
    message = (f"map_quality: {name} must be an (N, 2) array of points in metres, got "
               f"shape {shape}")
    with pytest.raises(ValueError, match=f"^{re_escape(message)}$"):
        map_quality(grid, truth, sensors)


def test_map_quality_takes_a_single_point_and_empty_lists():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 4, 4))
    grid.counts[2, 2] = 11
    q = map_quality(grid, [[2.5, 2.5]], [[2.5, 3.0]], near_m=1.0)
    assert q == MapQuality(1.0, 1.0, 1, 1)
    q = map_quality(grid, [], [[2.5, 3.0]], near_m=1.0)
    assert (q.precision, q.n_marked, q.n_boundary) == (0.0, 1, 0)
