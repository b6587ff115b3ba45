"""The OMPL sampling planners (``planning.sampling``): valid paths on the vehicle's own map
against a brute-force free-space oracle, the cases of the problem (blocked start,
smeared door, goal out of reach, unknown cells forbidden, a place tried), the reuse of
the previous path, determinism (same seed, any order, another process, two workers),
OMPL's output routed into logging, no leak report at exit, and a missing OMPL as one
line."""

import hashlib
import logging
import math
import subprocess
import sys

import numpy as np
import pytest

from helpers import drawn_map
from sonarnav.config import Config, GridConfig
from sonarnav.evaluation.experiment import make_experiment, open_executor, run_experiment
from sonarnav.evaluation.store import TIMING_COLUMNS, ResultStore
from sonarnav.evaluation.tasks import Task
from sonarnav.geometry import Pose
from sonarnav.planning import make_global, make_planner, planner_names, sampling
from sonarnav.planning.route import (
    RouteConfig,
    block_radius_m,
    clearance_field,
    plan_route,
    undeclared,
)
from sonarnav.planning.sampling import OMPL_PLANNERS, MissingDependency, SampledRoute
from sonarnav.sim.simulator import run_episode
from sonarnav.world import load_world

pytest.importorskip("ompl")

ROUTE = RouteConfig()
RADIUS = Config().vehicle.radius_m
RES = ROUTE.map_cell_m
CARVING = GridConfig(cell_m=RES, model="carving", miss_shadow=True)


def _grid(width_m: float, height_m: float, walls=(), *, explored: bool = True):
    """A map of ``width_m`` × ``height_m`` with the rectangles ``walls`` ((x0, y0, x1, y1)
    m) occupied; every cell declared free or occupied unless not ``explored``."""
    return drawn_map(width_m, height_m, RES, walls, declared=None if explored else [],
                     config=CARVING)


def _engine(name: str, rng_seed: int = 0, **sampling_keys) -> SampledRoute:
    config = Config().with_overrides([f"sampling.{k}={v}" for k, v in sampling_keys.items()])
    engine = make_global(name, config, RADIUS)
    assert isinstance(engine, SampledRoute)
    engine.reset(np.random.default_rng(rng_seed))
    return engine


def _blocked(grid, radius_m: float) -> np.ndarray:
    """The oracle: scipy's distance to the nearest occupied centre within ``radius_m``."""
    return clearance_field(grid.counts >= grid.config.threshold, RES) <= radius_m


def _cells(grid, path: np.ndarray):
    g = grid.geometry
    ix, iy = g.world_to_cell(path[:, 0], path[:, 1])
    return np.atleast_1d(iy), np.atleast_1d(ix)


def _spacing(path: np.ndarray) -> float:
    return float(np.max(np.hypot(*np.diff(path, axis=0).T)))


WALLS = [(3.0, 0.0, 3.3, 4.0), (6.0, 2.0, 6.3, 6.0)]     # a slalom in 9 × 6 m


@pytest.mark.parametrize("name", list(OMPL_PLANNERS))
def test_every_point_and_motion_of_the_path_is_free_on_the_vehicles_map(name):
    grid = _grid(9.0, 6.0, WALLS)
    route = _engine(name).plan(grid, (1.0, 1.0), (8.0, 1.0), 0.0)
    assert route.reachable and not route.relaxed
    assert route.target == (8.0, 1.0)
    assert np.allclose(route.path[0], (1.0, 1.0)) and np.allclose(route.path[-1], (8.0, 1.0))
    assert _spacing(route.path) <= 0.5 * RES + 1e-9    # the points motions are checked at
    blocked = _blocked(grid, block_radius_m(RADIUS, RES))
    assert not blocked[_cells(grid, route.path)].any()
    assert np.array_equal(~np.isfinite(route.cost), blocked)
    # the slalom: around the first wall's top and the second's bottom
    assert route.path[:, 1].max() > 4.0 - 1e-9 and route.path[:, 1].min() < 2.0 + 1e-9
    straight = math.dist((1.0, 1.0), (8.0, 1.0))
    assert straight < route.length_m < 4 * straight


def test_the_optimising_planners_shorten_the_first_solution_and_cut_no_walls():
    grid = _grid(9.0, 6.0, WALLS)

    def mean_length(name, **keys):
        return np.mean([_engine(name, seed, **keys).plan(grid, (1.0, 1.0), (8.0, 1.0),
                                                         0.0).length_m for seed in range(3)])

    assert mean_length("rrt-star", simplify=False) < 0.9 * mean_length("rrt", simplify=False)
    # no path through free cells is shorter than the 8-connected search's on costs of 1
    # over the same cells, less its most (octile / Euclidean <= 1 / cos 22.5°) and the
    # corners of a few cells
    plain = RouteConfig(soft_weight=0.0, unknown_cost=0.0, hysteresis=1.0)
    shortest = plan_route(grid, (1.0, 1.0), (8.0, 1.0), plain, RADIUS, 0.0).length_m
    bound = shortest * math.cos(math.pi / 8) - 4 * RES
    for name in OMPL_PLANNERS:
        assert mean_length(name) > bound, name


def _curvature(path: np.ndarray) -> np.ndarray:
    """Turn (rad) per metre at each inner point of a polyline: the change of direction
    between its two segments over their mean length."""
    d = np.diff(path, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(heading))))
    return turn / (0.5 * (np.hypot(*d[:-1].T) + np.hypot(*d[1:].T)))


def test_the_dubins_path_turns_no_tighter_than_r_t_and_leaves_along_the_nose():
    config = Config()
    r_t = config.vehicle.turn_radius_m(config.vehicle.max_speed_mps)
    grid = _grid(9.0, 6.0, WALLS)
    engine = make_global("dubins-rrt-star", config, RADIUS)
    engine.reset(np.random.default_rng(0))
    yaw = math.radians(60)
    route = engine.plan(grid, (1.0, 1.0), (8.0, 1.0), 0.0, yaw=yaw)
    assert route.reachable
    first = route.path[1] - route.path[0]
    assert abs(math.atan2(first[1], first[0]) - yaw) < 0.05
    inner = route.path[:-3]                    # the last, unchecked join to the goal aside
    assert _curvature(inner).max() <= 1.05 / r_t
    # the geometric planners' paths turn at corners: hover-and-turn where they do
    corners = _engine("rrt-connect").plan(grid, (1.0, 1.0), (8.0, 1.0), 0.0).path
    assert _curvature(corners).max() > 5 / r_t


def test_a_start_in_the_blocked_band_starts_the_tree_from_the_nearest_free_cell():
    grid = _grid(9.0, 6.0, WALLS)
    start = (3.05 - RADIUS, 2.0)             # the wall's edge nearer than the vehicle radius
    route = _engine("rrt-connect").plan(grid, start, (8.0, 1.0), 0.0)
    assert route.reachable
    assert np.allclose(route.path[0], start)
    blocked = _blocked(grid, block_radius_m(RADIUS, RES))
    assert blocked[_cells(grid, route.path[:1])].all()
    # joined unchecked to a valid cell at most 3 cells (and its neighbours) away
    beyond = np.hypot(*(route.path - start).T) > 5 * RES
    assert beyond.sum() > 0.9 * len(route.path)
    assert not blocked[_cells(grid, route.path[beyond])].any()


def _door_between(width_cells: int):
    """A wall across the map at x = 4 m with a gap of ``width_cells`` cells."""
    gap_y0 = 2.4
    return _grid(8.0, 6.0, [(4.0, 0.0, 4.3, gap_y0),
                            (4.0, gap_y0 + width_cells * RES, 4.3, 6.0)])


def test_a_door_the_smear_narrowed_is_passed_with_the_relaxed_radius_as_the_route_does():
    doors = [(k, plan_route(_door_between(k), (1.0, 3.0), (7.0, 3.0), ROUTE, RADIUS, 0.0))
             for k in range(2, 30)]
    width = next(k for k, r in doors if r.reachable and r.relaxed)
    grid = _door_between(width)
    engine = _engine("rrt-connect")
    route = engine.plan(grid, (1.0, 3.0), (7.0, 3.0), 0.0)
    assert route.reachable and route.relaxed
    # the relaxed path is kept as long as it stays free with the radius it was planned on
    kept = engine.plan(grid, tuple(route.path[2]), (7.0, 3.0), 1.0)
    assert np.array_equal(kept.path, route.path[2:]) and kept.relaxed
    assert engine.stats["kept"] == 1
    assert not _blocked(grid, RADIUS)[_cells(grid, route.path)].any()
    assert _blocked(grid, block_radius_m(RADIUS, RES))[_cells(grid, route.path)].any()
    # one cell wider: no need to relax
    assert not _engine("rrt-connect").plan(_door_between(width + 2), (1.0, 3.0), (7.0, 3.0),
                                           0.0).relaxed


def test_a_goal_out_of_reach_gives_an_approximate_route_towards_it():
    grid = _grid(8.0, 6.0, [(5.0, 2.0, 7.5, 2.3), (5.0, 4.0, 7.5, 4.3), (5.0, 2.0, 5.3, 4.3),
                            (7.2, 2.0, 7.5, 4.3)])     # a closed box round the goal
    route = _engine("rrt").plan(grid, (1.0, 1.0), (6.2, 3.1), 0.0)
    assert not route.reachable
    assert route.target == tuple(route.path[-1])
    assert not _blocked(grid, RADIUS)[_cells(grid, route.path)].any()
    assert math.dist(route.target, (6.2, 3.1)) < math.dist((1.0, 1.0), (6.2, 3.1))


def test_unknown_cells_forbidden_keep_the_path_in_declared_free_space():
    grid = _grid(9.0, 6.0, explored=False)
    grid.explored[:, :] = False
    grid.explored[: round(2.0 / RES), :] = True           # a declared-free strip y < 2 m
    grid.explored[:, : round(2.0 / RES)] = True           # and x < 2 m
    grid.counts[grid.explored] = 0
    grid.touch()
    start, goal = (1.0, 5.0), (8.0, 1.0)
    free = _engine("rrt-connect").plan(grid, start, goal, 0.0)
    forbidden = _engine("rrt-connect", unknown="forbidden").plan(grid, start, goal, 0.0)
    assert free.reachable and forbidden.reachable
    assert undeclared(grid)[_cells(grid, free.path)].any()       # cuts the corner
    assert not undeclared(grid)[_cells(grid, forbidden.path)].any()


@pytest.mark.parametrize("seed", range(3))
def test_a_place_marked_tried_is_avoided_from_then_on(seed):
    grid = _grid(9.0, 6.0, [(4.0, 2.0, 5.0, 5.0)])   # the way below it is the short one
    engine = _engine("rrt-connect", seed)
    start, goal = (1.0, 1.5), (8.0, 1.5)
    assert engine.plan(grid, start, goal, 0.0).path[:, 1].max() < 2.0
    engine.mark_tried(grid, 4.5, 1.0, 1.2, 30.0)      # shuts the way below
    second = engine.plan(grid, start, goal, 1.0)
    assert second.reachable
    assert np.hypot(*(second.path - (4.5, 1.0)).T).min() > 1.2
    assert second.path[:, 1].max() > 5.0                # round the top


def test_an_unchanged_map_keeps_the_path_and_a_blocked_one_is_planned_again():
    grid = _grid(9.0, 6.0, WALLS)
    engine = _engine("rrt-star")
    first = engine.plan(grid, (1.0, 1.0), (8.0, 1.0), 0.0)
    kept = engine.plan(grid, tuple(first.path[3]), (8.0, 1.0), 1.0)
    assert engine.stats == {"plans": 2, "solves": 1, "kept": 1}
    assert np.array_equal(kept.path, first.path[3:]) and kept.t_s == 1.0
    # a wall appears across the path ahead
    far = first.path[len(first.path) // 2]
    x0, y0 = far[0] - 0.3, far[1] - 0.3
    blocked = _grid(9.0, 6.0, [*WALLS, (x0, y0, x0 + 0.6, y0 + 0.6)])
    again = engine.plan(blocked, tuple(first.path[3]), (8.0, 1.0), 2.0)
    assert engine.stats["solves"] == 2
    assert not _blocked(blocked, block_radius_m(RADIUS, RES))[_cells(blocked,
                                                                    again.path)].any()


def _digest(name: str, seed: int) -> str:
    grid = _grid(9.0, 6.0, WALLS)
    engine = _engine(name, seed)
    paths = [engine.plan(grid, (1.0, 1.0), (8.0, 1.0), 0.0).path]
    engine.mark_tried(grid, *paths[0][len(paths[0]) // 2], 0.5, 1.0)
    paths.append(engine.plan(grid, (1.0, 1.0), (8.0, 1.0), 1.0).path)
    return hashlib.sha256(b"".join(p.tobytes() for p in paths)).hexdigest()


@pytest.mark.parametrize("name", list(OMPL_PLANNERS))
def test_the_same_seed_plans_the_same_paths_whatever_was_planned_before(name):
    first = _digest(name, 3)
    assert _digest(name, 4) != first                 # the seed matters
    for other in OMPL_PLANNERS:                      # OMPL's generator is drawn from
        _digest(other, 9)
    assert _digest(name, 3) == first


def test_another_process_plans_the_same_paths_and_prints_nothing():
    here = {name: _digest(name, 3) for name in OMPL_PLANNERS}
    code = ("import json, sys; sys.path.insert(0, 'tests'); import test_sampling as t; "
            "print(json.dumps({n: t._digest(n, 3) for n in t.OMPL_PLANNERS}))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, cwd=str(_repo()))
    assert eval(done.stdout) == here
    assert done.stderr == ""            # no OMPL console output, no nanobind leak report


def _repo():
    from pathlib import Path
    return Path(__file__).resolve().parents[1]


def test_an_episode_is_the_same_twice_and_on_two_workers(tmp_path, tiny_world_yaml):
    world = tmp_path / "tiny.yaml"
    world.write_text(tiny_world_yaml)
    config = Config().with_overrides(["sim.time_limit_s=6", "sim.trapped_time_s=4"])
    tasks = [Task(str(world), Pose(1.0, 3.0, 0.3), (5.0, 3.0), "behind-box"),
             Task(str(world), Pose(1.0, 1.0, 0.0), (5.0, 4.5), "across")]
    experiment = make_experiment(tasks, ["rrt-connect", "rrt-star"], runs=2, seed=5,
                                 config=config)
    tables = []
    for workers in (1, 1, 2):
        with open_executor(workers=workers, planners=()) as executor, \
                ResultStore(tmp_path / f"{len(tables)}.db") as store:
            run_experiment(experiment, store, executor=executor)
            rows = store.episodes(experiment.experiment_id)
            tables.append(sorted(tuple((k, v) for k, v in r.items()
                                       if k not in TIMING_COLUMNS) for r in rows))
    assert len(tables[0]) == 8
    assert tables[0] == tables[1] == tables[2]


def test_ompl_messages_go_to_python_logging_not_the_console(caplog, capfd):
    tools = sampling.ompl()
    with caplog.at_level(logging.DEBUG, logger="sonarnav.planning.sampling"):
        tools.util.OMPL_WARN("a probe warning")
        tools.util.OMPL_INFORM("a probe message")
        tools.util.RNG.setSeed(7)            # OMPL complains of every reseed: dropped
        tools.log.flush()
    assert [(r.levelno, r.getMessage()) for r in caplog.records] == [
        (logging.INFO, "OMPL: Warning: a probe warning"),
        (logging.DEBUG, "OMPL: Info:    a probe message")]
    assert capfd.readouterr() == ("", "")


def test_a_missing_ompl_is_one_line_naming_the_planners_and_the_install(monkeypatch):
    sampling.ompl.cache_clear()
    monkeypatch.setitem(sys.modules, "ompl", None)         # import ompl now fails
    try:
        for name in OMPL_PLANNERS:
            with pytest.raises(MissingDependency, match=r"need OMPL.*pip install "
                                                        r"'sonarnav\[rrt\]'"):
                make_planner(name, Config())
        make_planner("vfh-star-global", Config())            # the others need none
    finally:
        monkeypatch.undo()
        sampling.ompl.cache_clear()


def test_the_cli_says_so_in_one_line_before_any_work(tmp_path):
    code = ("import sys; sys.modules['ompl'] = None; from sonarnav.cli import main; "
            f"sys.exit(main(['fly', '--planner', 'rrt-star', '--out', {str(tmp_path)!r}]))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "pip install 'sonarnav[rrt]'" in done.stderr
    assert list(tmp_path.iterdir()) == []


def test_every_sampling_planner_is_registered_and_flies_the_demo():
    assert {"rrt", "rrt-connect", "rrt-star", "informed-rrt-star"} <= set(planner_names())
    config = Config()
    world = load_world("fig3-1")
    for name in ("rrt-connect", "informed-rrt-star"):
        episode = run_episode(world, make_planner(name, config), config,
                              np.random.default_rng(1), record=False)
        assert episode.outcome == "reached", name


def test_a_recording_and_the_inspection_show_the_sampled_path(tmp_path):
    pytest.importorskip("mcap")
    from sonarnav.plotting.inspect import inspect_episode
    from sonarnav.recording.mcap_recorder import McapRecorder, read_recording

    config = Config().with_overrides(["sim.time_limit_s=4"])
    world = load_world("fig3-1")
    path = tmp_path / "flight.mcap"
    recorder = McapRecorder(path, world, world.goal, config)
    episode = run_episode(world, make_planner("rrt-connect", config), config,
                          np.random.default_rng(1), recorders=[recorder])
    routes = [m for m in read_recording(path) if m.topic == "/route/path"]
    decisions = episode.trace.decisions
    assert len(routes) == len(decisions) > 10
    last = decisions[-1].decision.record.route
    assert [(p["position"]["x"], p["position"]["y"]) for p in routes[-1].message["poses"]] \
        == [tuple(map(float, xy)) for xy in last.path]
    figure = inspect_episode(episode, len(decisions) // 2, tmp_path / "inspect.png",
                             planner_name="rrt-connect")
    assert figure.stat().st_size > 10_000


def test_the_global_planners_are_registered_by_name_once():
    from sonarnav.config.schema import ConfigError
    from sonarnav.planning import global_names, register_global

    assert global_names() == sorted(["dijkstra", *OMPL_PLANNERS])
    with pytest.raises(ConfigError, match=r"unknown global planner 'rrt-conect'; did you "
                                          r"mean 'rrt-connect'\?"):
        make_global("rrt-conect", Config(), RADIUS)
    with pytest.raises(ValueError, match="'dijkstra' is registered already"):
        register_global("dijkstra")(lambda config, radius_m: None)

