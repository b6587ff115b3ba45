"""The project's additions to the thesis: the thesis-literal preset turns each off, and
each addition works whatever the others are set to."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from helpers import observe
from sonarnav.config import PRESETS, THESIS_LITERAL, Config, ConfigError, preset
from sonarnav.geometry import GridGeometry, Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning import make_planner
from sonarnav.sim import run_episode
from sonarnav.types import Reading
from sonarnav.world import load_world

DOCS = Path(__file__).resolve().parents[1] / "docs" / "additions.md"


def test_thesis_literal_differs_from_default_in_exactly_the_additions():
    default, literal = preset("default").to_dict(), preset("thesis-literal").to_dict()
    differing = {f"{g}.{k}" for g in default for k in default[g]
                 if default[g][k] != literal[g][k]}
    assert differing == set(THESIS_LITERAL)
    for key, value in THESIS_LITERAL.items():
        group, name = key.split(".")
        assert literal[group][name] == value


def test_every_addition_is_documented():
    text = DOCS.read_text(encoding="utf-8")
    for key in THESIS_LITERAL:
        assert re.search(rf"`{re.escape(key)}`", text), key


def test_unknown_preset_is_refused_with_a_suggestion():
    with pytest.raises(ConfigError, match=r"unknown preset 'thesis-literl'; did you mean "
                                          r"'thesis-literal'\?"):
        preset("thesis-literl")
    assert set(PRESETS) == {"default", "thesis-literal"}


def test_a_missed_echo_marks_the_beam_explored_without_devoting():
    cfg = Config().with_overrides(["grid.devote_on_miss=false"])
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.15, 60, 60), cfg.grid)
    grid.update(Reading(0.0, "forward", 1.0, 4.5, 0.0, math.nan))
    assert (grid.counts == cfg.grid.initial).all()           # nothing de-voted
    ahead = grid.explored[30, 8:47]                          # row y = 4.575 m, x 1.2–7.05 m
    assert ahead.all() and not grid.explored[30, 47:].any()  # to 6.096 m, no farther
    assert not grid.explored[10].any()


@pytest.mark.parametrize("initial", [0, 9])
def test_the_brake_stops_short_of_unexplored_cells_only(initial):
    # an empty map: unexplored, the brake holds the speed down; explored (whatever the
    # initial count), full speed
    cfg = Config().with_overrides([f"grid.initial={initial}"])
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.15, 80, 80), cfg.grid)
    planner = make_planner("vfh-plus", cfg)
    obs = observe(grid, Pose(6.0, 6.0, 0.0), (11.0, 6.0), speed=1.5)
    assert planner.decide(obs).command.speed < 0.5
    grid.explored[...] = True
    planner.reset(np.random.default_rng(0))
    assert planner.decide(obs).command.speed == pytest.approx(1.524)


def test_thesis_literal_flies_at_full_speed_off_the_nose():
    # the goal behind the vehicle: the default hovers and yaws, the thesis's vehicle
    # "does not slow down unless all viable directions are blocked" (§4.2)
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.15, 80, 80))
    grid.explored[...] = True
    obs = observe(grid, Pose(6.0, 6.0, 0.0), (1.0, 6.0))
    for name in ("vff", "vfh", "vfh-plus", "vfh-star", "bendy-ruler"):
        assert make_planner(name, preset("default")).decide(obs).command.speed == 0.0
        literal = make_planner(name, preset("thesis-literal")).decide(obs)
        assert literal.command.speed == pytest.approx(1.524)


def _fly(*overrides):
    cfg = Config().with_overrides([*overrides, "sim.time_limit_s=60"])
    return run_episode(load_world("perpendicular-wall"), make_planner("vfh-star", cfg),
                       cfg, np.random.default_rng(0), record=False)


@pytest.mark.slow
def test_cells_starting_at_zero_do_not_immobilise_the_vehicle():
    # the brake used to take every cell with c >= initial for unexplored: with
    # initial = 0 that is every cell, and the vehicle never moved (path 0.0 m). Starting
    # at 0 is the thesis's early map, which it found collision-prone (§3.2), so only
    # the flying is asserted, not the outcome.
    assert _fly("grid.initial=0").path_length_m > 5.0


@pytest.mark.slow
def test_thesis_devoting_with_the_brake_reaches_the_goal():
    # de-voting only in front of a return left open space "unexplored" for the brake,
    # and the vehicle crawled (11.75 m in 60 s)
    assert _fly("grid.devote_on_miss=false").outcome == "reached"


@pytest.mark.parametrize(("overrides", "front_count"), [
    ([], 8), (["grid.initial=0"], 0), (["grid.devote_on_miss=false"], 8)])
def test_cells_declared_free_whatever_the_grid_settings(overrides, front_count):
    # a 2 m return straight ahead (+x) from (1.0, 4.5): the cells in front of the arc are
    # de-voted and declared free, the arc (votes not yet cancelled) and the cells no beam
    # covered are not; a beam with no return declares its cells free even when it
    # de-votes nothing (grid.devote_on_miss=false)
    cfg = Config().with_overrides(overrides)
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.15, 60, 60), cfg.grid)
    grid.update(Reading(0.0, "forward", 1.0, 4.5, 0.0, 2.0))
    grid.update(Reading(0.0, "forward", 1.0, 1.5, 0.0, math.nan))
    undeclared = grid.undeclared_window(4.575, 4.575, 61)     # the whole grid, offset 0
    row, miss_row = 30, 10                                      # y = 4.575 m and 1.575 m
    assert grid.counts[row, 15] == front_count and not undeclared[row, 15]   # x = 2.325 m
    assert grid.counts[row, 19] == cfg.grid.initial + 1 and undeclared[row, 19]  # 2.925 m
    assert undeclared[row, 30] and undeclared[45, 15]           # behind the arc; beside
    assert not undeclared[miss_row, 15:45].any()                # looked through, no echo
