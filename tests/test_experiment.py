"""Experiments: paired, executor-independent seeding; identical rows on every executor;
interrupted runs resume to the same table; failures are recorded, never lose rows."""

import hashlib
import importlib.util
import json
import multiprocessing
import os
import signal
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from sonarnav import planning as planners
from sonarnav.config import Config
from sonarnav.evaluation.experiment import (
    ExperimentError,
    WorkerPool,
    episode_seed,
    make_experiment,
    open_executor,
    random_experiment,
    run_episode_spec,
    run_experiment,
)
from sonarnav.evaluation.store import TIMING_COLUMNS, ResultStore, StoreError
from sonarnav.evaluation.summary import markdown_report, summarize
from sonarnav.evaluation.tasks import Task, TaskError
from sonarnav.geometry import Pose
from sonarnav.planning import make_planner
from sonarnav.planning.base import Decision
from sonarnav.sim.simulator import run_episode
from sonarnav.types import Command
from sonarnav.world import load_world

FAST = Config().with_overrides(["sim.time_limit_s=3", "sim.trapped_time_s=2"])


@pytest.fixture
def tiny(tmp_path, tiny_world_yaml):
    path = tmp_path / "tiny.yaml"
    path.write_text(tiny_world_yaml)
    return str(path)


def _tasks(world):
    return [Task(world, Pose(1.0, 1.0, 0.0), (2.5, 1.2), "near"),
            Task(world, Pose(1.0, 3.0, 0.3), (5.0, 3.0), "behind-box")]


def _experiment(world, **kw):
    return make_experiment(_tasks(world), ["vfh", "vfh*"], seed=5, config=FAST, **kw)


def _deterministic(rows):
    return sorted(tuple((k, v) for k, v in r.items() if k not in TIMING_COLUMNS)
                  for r in rows)


def _run(experiment, db, **kw):
    with ResultStore(db) as store:
        run_experiment(experiment, store, **kw)
        return store.episodes(experiment.experiment_id), store.paths(experiment.experiment_id)


# --------------------------------------------------------------------------- seeding

def test_episode_seeds_pair_planners_and_differ_between_tasks_and_runs(tiny):
    experiment = _experiment(tiny, runs=2)
    specs = experiment.specs()
    assert experiment.planners == ["vfh", "vfh-star"]  # alias resolved
    by_key = {(s.task.task_id, s.run, s.planner): s.seed for s in specs}
    for task in ("near", "behind-box"):
        for run in (0, 1):
            assert by_key[(task, run, "vfh")] == by_key[(task, run, "vfh-star")]
            assert by_key[(task, run, "vfh")] == episode_seed(5, task, run)
    assert len({by_key[(t, r, "vfh")] for t in ("near", "behind-box") for r in (0, 1)}) == 4
    assert all(0 <= s < 2 ** 63 for s in by_key.values())
    # the planner list (order, length) does not change the seeds
    other = make_experiment(_tasks(tiny), ["vfh-star"], runs=2, seed=5, config=FAST)
    assert {(s.task.task_id, s.run): s.seed for s in other.specs()} == \
        {(t, r): s for (t, r, p), s in by_key.items() if p == "vfh-star"}
    assert episode_seed(6, "near", 0) != episode_seed(5, "near", 0)


def test_experiment_id_depends_on_seed_parameters_and_tasks_only(tiny):
    base = _experiment(tiny)
    assert base.experiment_id == make_experiment(_tasks(tiny), ["vff"], runs=3, seed=5,
                                                 config=FAST).experiment_id
    assert base.experiment_id != make_experiment(_tasks(tiny), ["vfh"], seed=6,
                                                 config=FAST).experiment_id
    slower = FAST.with_overrides(["vehicle.max_speed_mps=1.0"])
    assert base.experiment_id != make_experiment(_tasks(tiny), ["vfh"], seed=5,
                                                 config=slower).experiment_id


def test_experiment_id_counts_a_map_file_by_its_content_not_its_path(tiny, tmp_path,
                                                                    tiny_world_yaml):
    base = _experiment(tiny)
    elsewhere = tmp_path / "elsewhere" / "tiny.yaml"
    elsewhere.parent.mkdir()
    elsewhere.write_text(tiny_world_yaml)
    assert _experiment(str(elsewhere)).experiment_id == base.experiment_id
    moved = tmp_path / "moved" / "tiny.yaml"
    moved.parent.mkdir()
    moved.write_text(tiny_world_yaml.replace("[2.6, 2.6], max: [3.4, 3.4]",
                                             "[2.6, 3.6], max: [3.4, 4.4]"))
    changed = _experiment(str(moved))
    assert changed.experiment_id != base.experiment_id
    # the id of earlier versions counted the file's short name only: it cannot tell them
    assert changed.former_id == base.former_id != base.experiment_id
    # built-in worlds count by name, and their experiments keep the id they always had
    builtin = random_experiment(["room"], ["vfh"], n_tasks=2, seed=0, config=FAST)
    assert builtin.former_id is None
    formula = {"seed": 0, "config": FAST.to_dict(), "tasks": [
        [t.label, t.task_id, t.start.x, t.start.y, t.start.yaw, *t.goal]
        for t in builtin.tasks]}
    assert builtin.experiment_id == hashlib.sha256(
        json.dumps(formula, sort_keys=True).encode()).hexdigest()[:12]


def test_a_map_file_changed_after_the_experiment_was_built_is_not_flown(tiny, tmp_path,
                                                                        tiny_world_yaml):
    experiment = _experiment(tiny)
    with open(tiny, "w") as handle:
        handle.write(tiny_world_yaml.replace("[2.6, 2.6]", "[2.5, 2.5]"))
    with open_executor(workers=2) as pool:   # workers read the file as it is now
        rows, _ = _run(experiment, tmp_path / "r.db", executor=pool)
    assert {r["outcome"] for r in rows} == {"error"}
    assert "has changed since the experiment was built" in rows[0]["message"]


def test_random_tasks_of_a_world_do_not_depend_on_the_other_worlds(tiny, tmp_path,
                                                                    tiny_world_yaml):
    other = tmp_path / "other.yaml"
    other.write_text(tiny_world_yaml.replace("[2.6, 2.6], max: [3.4, 3.4]",
                                             "[1.0, 1.0], max: [2.0, 2.0]"))
    alone = random_experiment([tiny], ["vfh"], n_tasks=3, seed=1, config=FAST)
    both = random_experiment([str(other), tiny], ["vfh"], n_tasks=3, seed=1, config=FAST)
    assert both.tasks[3:] == alone.tasks
    assert [t.label for t in both.tasks] == ["other"] * 3 + ["tiny"] * 3
    assert all(v > 0 for v in alone.shortest_path_m.values())


def test_tasks_the_vehicle_cannot_fly_are_refused_with_their_origin(tiny):
    bad = Task(tiny, Pose(3.0, 3.0, 0.0), (5.0, 5.0), "in-box", origin="t.csv, row 4")
    with pytest.raises(TaskError, match=r"t\.csv, row 4: start \(3\.00, 3\.00\) is inside"):
        make_experiment([bad], ["vfh"], config=FAST)
    with pytest.raises(ValueError, match="unknown planner 'nope'"):
        make_experiment(_tasks(tiny), ["nope"], config=FAST)


# --------------------------------------------------------------------------- executors

def test_serial_two_processes_and_dask_give_identical_rows(tiny, tmp_path):
    # 12 episodes: the pool ships them in chunks of 3, 2 and 1; then a second experiment
    # on the same (warm) pool and cluster
    experiments = [_experiment(tiny, runs=3, path_runs=2),
                   make_experiment(_tasks(tiny), ["vfh-plus"], runs=2, seed=6, config=FAST)]
    serial = [_run(e, tmp_path / f"serial{i}.db") for i, e in enumerate(experiments)]
    rows, paths = serial[0]
    assert len(rows) == 12 and len(serial[1][0]) == 4
    assert {r["outcome"] for r in rows} <= {"reached", "timeout", "trapped", "collision"}
    assert len(paths) == 8 and all(len(p) >= 2 for p in paths.values())
    with open_executor(workers=2) as pool:
        assert isinstance(pool, WorkerPool)
        pooled = [_run(e, tmp_path / f"pool{i}.db", executor=pool)
                  for i, e in enumerate(experiments)]
    for (rows, paths), (other_rows, other_paths) in zip(serial, pooled, strict=True):
        assert _deterministic(other_rows) == _deterministic(rows)
        assert other_paths == paths
    if importlib.util.find_spec("distributed") is None:
        pytest.skip("dask[distributed] is not installed")
    with open_executor(workers=2, dask="local") as dask:
        dasked = [_run(e, tmp_path / f"dask{i}.db", executor=dask)
                  for i, e in enumerate(experiments)]
    for (rows, paths), (other_rows, other_paths) in zip(serial, dasked, strict=True):
        assert _deterministic(other_rows) == _deterministic(rows)
        assert other_paths == paths


def test_a_killed_pool_worker_stops_the_run_and_the_pool_resumes_it(tiny, tmp_path):
    experiment = _experiment(tiny, runs=2)
    full, _ = _run(experiment, tmp_path / "full.db")
    db = tmp_path / "cut.db"
    with open_executor(workers=2) as pool, ResultStore(db) as store:
        assert isinstance(pool, WorkerPool)
        pool.wait_ready()
        victim, killed = pool.pids[0], []

        def kill_a_worker(row):
            if not killed:            # once: the pid is free again after that
                killed.append(os.kill(victim, signal.SIGKILL))

        with pytest.raises(ExperimentError, match=r"worker process died after \d+ of 8 "
                                                  r"episodes.*exit status -9.*--resume"):
            run_experiment(experiment, store, executor=pool, on_result=kill_a_worker)
        stored = len(store.episodes())
        assert 1 <= stored < 8
        # the pool starts new workers for its next run, which stores only what is missing
        assert run_experiment(experiment, store, executor=pool, resume=True) == 8 - stored
        assert victim not in pool.pids
        assert _deterministic(store.episodes()) == _deterministic(full)


def _wait_until_dead(pid: int, timeout_s: float = 30.0) -> None:
    """Until ``pid`` is a zombie or gone (a forkserver's child: not ours to wait for)."""
    deadline = time.monotonic() + timeout_s
    stat = Path(f"/proc/{pid}/stat")
    while time.monotonic() < deadline:
        try:
            if stat.read_text().rsplit(")", 1)[1].split()[0] in "ZX":
                return
        except (FileNotFoundError, ProcessLookupError):
            return
        time.sleep(0.01)
    raise AssertionError(f"process {pid} still runs {timeout_s} s after SIGKILL")


def test_a_worker_that_died_waiting_for_episodes_stops_the_run_with_the_same_error(
        tiny, tmp_path):
    # the worker has asked for episodes and is gone before they are sent: the send
    # breaks its pipe, which is the same death as a closed pipe seen while waiting
    experiment = _experiment(tiny, runs=2)
    with open_executor(workers=2) as pool, ResultStore(tmp_path / "cut.db") as store:
        assert isinstance(pool, WorkerPool)
        pool.wait_ready()
        victim = pool.pids[0]
        os.kill(victim, signal.SIGKILL)
        _wait_until_dead(victim)
        with pytest.raises(ExperimentError, match=r"worker process died after \d+ of 8 "
                                                  r"episodes.*exit status.*--resume"):
            run_experiment(experiment, store, executor=pool)
        stored = len(store.episodes())
        assert run_experiment(experiment, store, executor=pool, resume=True) == 8 - stored


@pytest.mark.parametrize("workers", [1, 2])
def test_interrupted_run_resumes_to_the_uninterrupted_table(tiny, tmp_path, workers):
    experiment = _experiment(tiny)
    full, _ = _run(experiment, tmp_path / "full.db")
    db = tmp_path / "cut.db"
    seen = []

    def stop_after_two(row):
        seen.append(row)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt), open_executor(workers=workers) as executor, \
            ResultStore(db) as store:
        run_experiment(experiment, store, executor=executor, on_result=stop_after_two)
    with ResultStore(db) as store:
        assert len(store.episodes()) == 2
        with pytest.raises(StoreError, match="add --resume"):
            run_experiment(experiment, store)
    with open_executor(workers=workers) as executor:
        resumed, _ = _run(experiment, db, executor=executor, resume=True)
    assert _deterministic(resumed) == _deterministic(full)
    assert summarize(resumed) == summarize(full)


class _Boom:
    """A planner that fails on its third decision."""

    name = "boom"

    def __init__(self, config):
        self.calls = 0

    def reset(self, rng):
        self.calls = 0

    def decide(self, observation):
        self.calls += 1
        if self.calls == 3:
            raise RuntimeError("histogram exploded")
        return Decision(Command(heading=0.0, speed=0.5))


class _Crash(_Boom):
    """A planner whose worker process dies."""

    name = "crash"

    def decide(self, observation):
        os._exit(3)


@pytest.fixture
def failing_planners():
    """``boom`` and ``crash`` registered for one test."""
    planners.register("boom")(_Boom)
    planners.register("crash")(_Crash)
    yield
    planners.unregister("boom")
    planners.unregister("crash")


@pytest.mark.usefixtures("failing_planners")
def test_planner_exception_is_recorded_as_error_and_others_kept(tiny, tmp_path):
    experiment = make_experiment(_tasks(tiny), ["vfh", "boom"], seed=5, config=FAST)
    rows, _ = _run(experiment, tmp_path / "r.db")
    errors = [r for r in rows if r["planner"] == "boom"]
    assert [r["outcome"] for r in errors] == ["error", "error"]
    assert errors[0]["message"] == "RuntimeError: histogram exploded"
    assert errors[0]["reached"] == 0 and errors[0]["time_s"] is None
    assert [r["outcome"] != "error" for r in rows if r["planner"] == "vfh"] == [True, True]


@pytest.mark.usefixtures("failing_planners")
def test_a_killed_worker_stops_the_run_keeping_finished_rows(tiny, tmp_path):
    experiment = make_experiment(_tasks(tiny)[:1], ["vfh"], seed=5, config=FAST)
    with ResultStore(tmp_path / "r.db") as store:
        run_experiment(experiment, store)
        crashing = make_experiment(_tasks(tiny)[:1], ["vfh", "crash"], seed=5, config=FAST)
        pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"))
        with pool, pytest.raises(ExperimentError, match=r"worker process died.*--resume"):
            run_experiment(crashing, store, executor=pool, resume=True)
        assert [r["planner"] for r in store.episodes()] == ["vfh"]


# --------------------------------------------------------------------------- BARN protocol

def test_an_episode_the_no_progress_rule_ended_is_also_flown_to_the_time_limit():
    # close quarters, no progress for 10 s ends an episode of at most 40 s: some flights
    # stall for good, one reaches the goal later (a slow detour, not a stall)
    world = load_world("close-quarters")
    config = Config().with_overrides(["sim.time_limit_s=40", "sim.trapped_time_s=10"])
    without = config.with_overrides(["sim.trapped_time_s=40"])
    tasks = [Task("close-quarters", world.start, world.goal, "cq")]
    experiment = make_experiment(tasks, ["vfh-star", "vfh"], runs=3, seed=1, config=config)
    rows = []
    for spec in experiment.specs():
        row, _ = run_episode_spec(spec)
        rows.append(row)
        oracle = run_episode(world, make_planner(spec.planner, without), without,
                             np.random.default_rng(spec.seed), start=world.start,
                             goal=world.goal, record=False)
        if row["outcome"] == "trapped":
            expected = "timeout" if oracle.outcome == "trapped" else oracle.outcome
            assert (row["time_limit_outcome"], row["time_limit_time_s"]) == \
                (expected, oracle.time_s)
            assert row["time_limit_time_s"] > row["time_s"]
        else:
            assert (row["time_limit_outcome"], row["time_limit_time_s"]) == \
                (row["outcome"], row["time_s"])
    trapped = [r["time_limit_outcome"] for r in rows if r["outcome"] == "trapped"]
    assert {"reached", "timeout"} <= set(trapped)       # both kinds are exercised
    stats = summarize(rows)["planners"]["vfh-star"]
    mine = [r for r in rows if r["planner"] == "vfh-star"]
    assert stats["time_limit_successes"] == sum(r["time_limit_outcome"] == "reached"
                                                for r in mine)
    assert sum(stats["trapped_then"].values()) == stats["trapped"]
    report = markdown_report(summarize(rows), rows)
    assert "With the time limit as the only end (BARN protocol)" in report
    assert "reached later" in report and "stalled" in report
    kinds = Counter(r["failure"] for r in mine if r["failure"])
    assert stats["failure_kinds"] == dict(sorted(kinds.items()))
    assert "Failure kinds (from the vehicle's own final map)" in report

