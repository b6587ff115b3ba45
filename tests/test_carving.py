"""Arc carving (``grid.model = "carving"``, mapping/carving.py): hand-computed readings,
the compiled kernel against its NumPy reference, and a door that stays open more often."""

import math

import numpy as np
import pytest

from sonarnav.config import Config, ConfigError, GridConfig
from sonarnav.evaluation.map_probes import (
    door_gap_m,
    door_trials,
    door_world,
    post_size,
    post_world,
)
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.types import Reading
from sonarnav.world import load_world
from test_certainty import ARC, FRONT, SENSOR, SMALL, reading

CARVING = GridConfig(model="carving")
# A second sensor four cells above SENSOR, also looking +x: at ix = 10 its beam covers
# rows 6 … 10 (|j'| <= 3 about row 9), so a return at 2 m sweeps free the arc cells
# (iy 6, 7, 8; ix 10) of a 1 m return from SENSOR and leaves (iy 2 … 5; ix 10) alone.
ABOVE = (SENSOR[0], SENSOR[1] + 0.4)
SWEPT_ARC = {(iy, 10) for iy in (6, 7, 8)}
OPEN_ARC = ARC - SWEPT_ARC


def test_thesis_voting_is_the_default():
    assert GridConfig().model == "voting"
    grid = CertaintyGrid(SMALL)
    assert grid.free_seen.size == 0 and grid.arc_seen.size == 0
    with pytest.raises(ConfigError, match="grid.model must be one of voting, carving"):
        Config().with_overrides(["grid.model=votes"])
    assert Config().with_overrides(["grid.model=carving"]).grid.model == "carving"


def test_a_single_reading_votes_as_the_thesis_does():
    grid = CertaintyGrid(SMALL, CARVING)
    grid.update(reading(1.0))
    thesis = CertaintyGrid(SMALL)
    thesis.update(reading(1.0))
    assert np.array_equal(grid.counts, thesis.counts)
    assert {(int(a), int(b)) for a, b in zip(*np.nonzero(grid.arc_seen), strict=True)} == ARC
    assert {(int(a), int(b)) for a, b in zip(*np.nonzero(grid.free_seen), strict=True)} \
        == FRONT
    assert set(np.unique(grid.free_seen)) == {0, 1}


def test_arc_cells_seen_free_by_another_beam_are_carved():
    grid = CertaintyGrid(SMALL, CARVING)
    thesis = CertaintyGrid(SMALL)
    for g in (grid, thesis):
        g.update(reading(2.0, *ABOVE))
        g.update(reading(2.0, *ABOVE))
    for cell in SWEPT_ARC:
        assert grid.counts[cell] == 7 and grid.free_seen[cell] == 2
    grid.update(reading(1.0))
    thesis.update(reading(1.0))
    for cell in OPEN_ARC:            # 9 + 1: voted
        assert grid.counts[cell] == 10 == thesis.counts[cell]
        assert grid.arc_seen[cell] == 1
    for cell in SWEPT_ARC:           # 9 − 2, then carved: left as it is
        assert grid.counts[cell] == 7 and thesis.counts[cell] == 8
        assert grid.arc_seen[cell] == 0 and grid.free_seen[cell] == 2


def test_a_wholly_carved_arc_is_voted_as_the_thesis_does():
    grid = CertaintyGrid(SMALL, CARVING)
    for _ in range(2):
        grid.update(reading(2.0))    # every cell of the 1 m arc swept free twice
    grid.update(reading(1.0))
    for cell in ARC:                 # 9 − 2 + 1
        assert grid.counts[cell] == 8 and grid.arc_seen[cell] == 1


def test_a_cell_voted_often_is_not_carved_by_a_few_free_sweeps():
    grid = CertaintyGrid(SMALL, CARVING)
    for _ in range(20):
        grid.update(reading(1.0))    # arc_seen 20 > carve_ratio 8 · free_seen 2 below
    grid.update(reading(2.0, *ABOVE))
    grid.update(reading(2.0, *ABOVE))
    grid.update(reading(1.0))
    for cell in SWEPT_ARC:           # 20 − 2 + 1
        assert grid.counts[cell] == 19 and grid.arc_seen[cell] == 21


def test_misses_devote_as_the_thesis_does_but_are_not_free_sweeps():
    grid = CertaintyGrid(SMALL, CARVING)
    grid.update(reading(math.nan))
    thesis = CertaintyGrid(SMALL)
    thesis.update(reading(math.nan))
    assert np.array_equal(grid.counts, thesis.counts)
    assert not grid.free_seen.any() and not grid.arc_seen.any()
    assert grid.explored[5, 1:30].all()


def test_carving_kernel_equals_the_reference():
    world = load_world("course-c")
    config = Config().with_overrides(["grid.model=carving", "grid.carve_ratio=3"])
    fast = CertaintyGrid.for_world(world, config)
    slow = CertaintyGrid.for_world(world, config)
    rng = np.random.default_rng(8)
    x0, y0 = world.bounds[:2]
    points = rng.uniform((x0, y0), (x0 + 4, y0 + 4), size=(40, 2))   # overlapping beams
    for k in range(3000):
        r = math.nan if rng.random() < 0.2 else float(rng.uniform(0.0, 6.5))
        x, y = points[k % len(points)]
        item = Reading(0.0, "pan", float(x), float(y), float(rng.uniform(-4, 4)), r)
        fast.update(item)
        slow.update_reference(item)
    for name in ("counts", "explored", "echoed", "free_seen", "arc_seen"):
        assert np.array_equal(getattr(fast, name), getattr(slow, name)), name
    assert fast.free_seen.max() > 20 and fast.arc_seen.max() > 5
    assert len(np.unique(fast.counts)) > 5


def test_door_gap_and_post_size_on_hand_drawn_maps():
    world = door_world(1.0)
    grid = CertaintyGrid.for_world(world, Config())
    assert door_gap_m(grid, 1.0) == math.inf or door_gap_m(grid, 1.0) > 1.0  # all free
    g = grid.geometry
    ix, iy = g.world_to_cell(4.0, 6.0)
    grid.counts[iy, ix + 2] = 20          # a smeared cell two to the right of the centre
    grid.counts[iy, ix - 3] = 20
    assert door_gap_m(grid, 1.0) == pytest.approx(4 * g.resolution)
    post = CertaintyGrid.for_world(post_world(), Config())
    px, py = post.geometry.world_to_cell(4.0, 4.0)
    post.counts[py, px - 1:px + 2] = 20   # three cells in a row
    size = post_size(post)
    assert size.found and size.cells == 3
    assert size.extent_m == pytest.approx(3 * post.geometry.resolution)


def test_a_door_stays_open_more_often_with_carving():
    """Measured on the fixed routes of ``map_probes.door_routes`` (seed 0): the mapped gap
    of a 1.2 m door summed over the routes, and how often it leaves 0.84 m."""
    base = Config()
    voting = [t.gap_m for t in door_trials(1.2, base, seeds=(0,))]
    carving = [t.gap_m for t in door_trials(
        1.2, base.with_overrides(["grid.model=carving"]), seeds=(0,))]
    need = 2 * (base.vehicle.radius_m + base.planner.r_buffer_m)
    assert sum(g >= need for g in carving) > sum(g >= need for g in voting)
    assert sum(carving) > sum(voting)
