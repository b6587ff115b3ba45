"""Monte Carlo experiments: planners × tasks × runs, seeded, on any executor.

(Over 400 lines: building, running and resuming an experiment share its seeds, specs and executors.)

An ``Experiment`` is a list of tasks, the planners that fly each of them, a number of
runs per task (fresh sensor noise each run), a seed and one parameter set. It is a
**paired** design: every planner flies the same tasks with the same noise seed.

Seeding. The episode seed depends only on the experiment seed, the task id and the run,
never on the planner, the executor or the number of workers::

    SeedSequence(entropy=seed, spawn_key=(EPISODE_STREAM, key(task_id), run))

and is stored as a 63-bit integer; ``numpy.random.default_rng(episode_seed)`` is the
episode's generator, so ``sonarnav fly --seed EPISODE_SEED`` replays any stored episode.
Random tasks of a world come from ``spawn_key=(TASK_STREAM, key(world))``, so a world's
tasks do not depend on which other worlds are in the experiment.

Identity. The experiment id hashes what the episodes are made of (seed, parameters, and
each task: world, id, start, goal), never how a file was named: a built-in world counts
by its name, a map file by its content (``world_fingerprint``), so a tasks file reached
by another path, from another folder or through a link is the same experiment.

Executors. ``None`` runs episodes in this process; otherwise any
``concurrent.futures.Executor``: ``open_executor`` gives a local process pool or a Dask
cluster's executor (``distributed.Client.get_executor``). Each finished episode is
committed to the ``ResultStore`` before the next result is awaited, so an interruption
loses only the episodes still running.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import multiprocessing
import os
import signal
import threading
import time
from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from sonarnav.config import Config
from sonarnav.evaluation.store import StoreError
from sonarnav.evaluation.tasks import FreeSpace, Task, TaskError, sample_tasks, world_label
from sonarnav.planning import make_planner
from sonarnav.sim import check_task, run_episode
from sonarnav.world import World, builtin_names, load_world

TASK_STREAM, EPISODE_STREAM = 0, 1
MAX_TASKS = 10_000        # tasks of one experiment
MAX_EPISODES = 100_000    # tasks × runs × planners of one experiment
PATH_SAMPLE_S = 0.2  # recorded paths keep one pose every 0.2 s


class ExperimentError(RuntimeError):
    """An experiment stopped before all episodes ran (e.g. a worker process died)."""


def stable_key(text: str) -> int:
    """A 64-bit integer from a string, the same on every machine and Python run."""
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")


def episode_seed(seed: int, task_id: str, run: int) -> int:
    """The seed of episode (task, run) of an experiment: 63-bit, planner-independent."""
    state = np.random.SeedSequence(entropy=seed, spawn_key=(
        EPISODE_STREAM, stable_key(task_id), run)).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


def task_rng(seed: int, world: str) -> np.random.Generator:
    """Generator for the random tasks of ``world`` in an experiment of ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(
        entropy=seed, spawn_key=(TASK_STREAM, stable_key(world))))


WORLD_CACHE = 8                      # worlds a process keeps loaded
_worlds: dict[str, tuple[World, str]] = {}   # source → (world, fingerprint), oldest first


def _world(source: str, fingerprint: str | None = None, *, fresh: bool = False) -> World:
    """A world loaded once per process (worlds are read-only during episodes).

    ``fingerprint`` asks for that content (``world_fingerprint``; "" for a built-in
    world): a map file cached with another content is read again, and one that no longer
    has it is a ``TaskError`` (the file changed after the experiment was built). With
    ``fresh``, a map file is read again in any case (an experiment being built)."""
    cached = _worlds.pop(source, None)
    if cached is not None and not (fresh and not _is_builtin(source)) and \
            fingerprint in (None, cached[1]):
        _worlds[source] = cached
        return cached[0]
    world = load_world(source)
    found = "" if _is_builtin(source) else world_fingerprint(world)
    if fingerprint is not None and found != fingerprint:
        raise TaskError(f"world {source} has changed since the experiment was built (or "
                        "this worker reads another file there); build the experiment again "
                        "(another id) or restore the file")
    _worlds[source] = (world, found)
    while len(_worlds) > WORLD_CACHE:
        del _worlds[next(iter(_worlds))]
    return world


def _fingerprint_of(source: str) -> str:
    """The fingerprint of the world ``_world`` holds for ``source`` ("" if built-in)."""
    _world(source)
    return _worlds[source][1]


def world_fingerprint(world: World) -> str:
    """SHA-256 (hex) of what a flight sees of a world: the truth grid's placement and
    every cell's occupancy. Two map files with the same grid are the same world, whatever
    their names, paths or formats."""
    geometry = world.geometry
    digest = hashlib.sha256(json.dumps(
        [float(geometry.origin_x).hex(), float(geometry.origin_y).hex(),
         float(geometry.resolution).hex(), list(world.occupied.shape)]).encode())
    digest.update(np.packbits(world.occupied, axis=None).tobytes())
    return digest.hexdigest()


def _is_builtin(source: str) -> bool:
    return source in builtin_names()


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything a worker needs to fly one episode (picklable)."""

    experiment_id: str
    task: Task
    planner: str
    run: int
    seed: int
    config: Config
    shortest_path_m: float
    record_path: bool
    world_fingerprint: str = ""   # of a map-file world: the content the episode flies

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.planner, self.task.task_id, self.run)


@dataclass
class Experiment:
    """Planners × tasks × runs with one seed and one parameter set.

    Build it with ``make_experiment`` (checks the tasks and measures shortest paths).
    ``path_runs``: episodes of runs ``< path_runs`` keep their flown path for figures.
    """

    tasks: list[Task]
    planners: list[str]
    runs: int
    seed: int
    config: Config
    shortest_path_m: dict[str, float] = field(default_factory=dict)
    path_runs: int = 1
    description: str = ""
    #: ``world_fingerprint`` of every map-file world, by source (``make_experiment``
    #: fills it from the worlds it loads; a missing one is computed when needed)
    world_fingerprints: dict[str, str] = field(default_factory=dict, repr=False)
    #: the id under which a results store already holds this experiment, when that is
    #: the id of an older sonarnav (``match_store``); None: the content id
    stored_id: str | None = field(default=None, repr=False)

    @property
    def experiment_id(self) -> str:
        """12 hex digits identifying seed, parameters and tasks (not planners or runs,
        so adding either later extends the same paired experiment).

        A task counts by its world (a built-in world by name, a map file by
        ``world_fingerprint``, never by the path it was read from), id, start and goal.
        """
        return self.stored_id or self._hash(fingerprints=True)

    @property
    def former_id(self) -> str | None:
        """The id earlier sonarnav versions gave this experiment, when map files counted by
        their short name instead of their content, if it differs from the content id:
        results DBs written then hold the experiment under this id."""
        former = self._hash(fingerprints=False)
        return None if former == self._hash(fingerprints=True) else former

    def _hash(self, *, fingerprints: bool) -> str:
        tasks = []
        for t in self.tasks:
            entry: list = [t.label, t.task_id, t.start.x, t.start.y, t.start.yaw, *t.goal]
            if fingerprints and not _is_builtin(t.world):
                entry.append(self._fingerprint(t.world))
            tasks.append(entry)
        # a task list of built-in worlds only hashes exactly as it always has
        definition = {"seed": self.seed, "config": self.config.to_dict(), "tasks": tasks}
        text = json.dumps(definition, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    def _fingerprint(self, source: str) -> str:
        if source not in self.world_fingerprints:
            self.world_fingerprints[source] = _fingerprint_of(source)
        return self.world_fingerprints[source]

    def match_store(self, store) -> str:
        """The id to run and read this experiment under in ``store``: its content id, or
        ``former_id`` when only that one is stored (a DB of an older sonarnav), which is
        then kept in ``stored_id``; returns ``experiment_id``."""
        content = self._hash(fingerprints=True)
        former = self.former_id
        stored = {e["experiment_id"] for e in store.experiments()}
        self.stored_id = former if former in stored and content not in stored else None
        return self.experiment_id

    def definition(self) -> dict:
        """What the results store keeps of the experiment (``ResultStore.register``)."""
        return {"seed": self.seed, "runs": self.runs, "planners": list(self.planners),
                "n_tasks": len(self.tasks), "params": self.config.to_dict(),
                "description": self.description}

    @property
    def n_episodes(self) -> int:
        """Episodes in all: tasks × runs × planners."""
        return len(self.tasks) * self.runs * len(self.planners)

    def specs(self) -> list[EpisodeSpec]:
        """Every episode, ordered task, run, planner."""
        eid = self.experiment_id
        return [EpisodeSpec(eid, task, planner, run, episode_seed(self.seed, task.task_id, run),
                            self.config, self.shortest_path_m.get(task.task_id, math.nan),
                            run < self.path_runs, self.world_fingerprints.get(task.world, ""))
                for task in self.tasks for run in range(self.runs) for planner in self.planners]


def canonical_planners(names: Sequence[str], config: Config) -> list[str]:
    """Canonical planner names (aliases resolved); unknown names raise ``ValueError``."""
    out: list[str] = []
    for name in names:
        canonical = make_planner(name, config).name
        if canonical not in out:
            out.append(canonical)
    if not out:
        raise ValueError("give at least one planner")
    return out


def _check_size(n_tasks: int, runs: int, n_planners: int) -> None:
    """Refuse an experiment over ``MAX_TASKS`` tasks or ``MAX_EPISODES`` episodes before
    anything is built."""
    if n_tasks > MAX_TASKS:
        raise TaskError(f"an experiment has at most {MAX_TASKS:,} tasks, got {n_tasks:,} "
                        "(worlds × --runs, or rows of the tasks file)")
    if n_tasks * runs * n_planners > MAX_EPISODES:
        raise TaskError(f"an experiment has at most {MAX_EPISODES:,} episodes (tasks × runs × "
                        f"planners), got {n_tasks:,} × {runs:,} × {n_planners}")


def make_experiment(tasks: Sequence[Task], planners: Sequence[str], *, runs: int = 1,
                    seed: int = 0, config: Config | None = None, path_runs: int = 1,
                    description: str = "") -> Experiment:
    """Check ``tasks`` against their worlds and build the ``Experiment``.

    Loads every world once, rejects starts and goals the vehicle cannot fly
    (``TaskError`` naming the task's origin) and measures each task's shortest path.
    """
    config = config or Config()
    if not 1 <= runs <= MAX_EPISODES:
        raise TaskError(f"runs must be in [1, {MAX_EPISODES:,}], got {runs!r}")
    _check_size(len(tasks), runs, len(planners))
    repeated = sorted(i for i, n in Counter(t.task_id for t in tasks).items() if n > 1)
    if repeated:
        raise TaskError(f"task ids must be unique within an experiment; repeated: "
                        f"{', '.join(repeated)}")
    free: dict[str, FreeSpace] = {}
    shortest: dict[str, float] = {}
    fingerprints: dict[str, str] = {}
    for task in tasks:
        try:   # each map file read as it is now, once per experiment
            world = _world(task.world, fresh=task.world not in fingerprints)
            fingerprints[task.world] = _fingerprint_of(task.world)
            check_task(world, task.start, task.goal, config.vehicle.radius_m)
        except ValueError as exc:
            raise TaskError(f"{task.origin or task.task_id}: {exc}") from None
        if task.world not in free:
            free[task.world] = FreeSpace(world, config.vehicle.radius_m)
        shortest[task.task_id] = free[task.world].shortest_path_m(
            task.start.xy, task.goal, config.sim.goal_tolerance_m)
    return Experiment(list(tasks), canonical_planners(planners, config), runs, seed, config,
                      shortest, path_runs, description,
                      {source: fp for source, fp in fingerprints.items() if fp})


def random_experiment(worlds: Sequence[str], planners: Sequence[str], *, n_tasks: int = 25,
                      seed: int = 0, config: Config | None = None, **sampling) -> Experiment:
    """``n_tasks`` random start/goal pairs in each world (``tasks.sample_tasks``), flown
    once each by every planner (the thesis's Table 5.1 design)."""
    config = config or Config()
    _check_size(n_tasks * len(worlds), 1, len(planners))
    tasks: list[Task] = []
    for source in worlds:
        world = _world(source, fresh=True)
        tasks += sample_tasks(world, n_tasks, task_rng(seed, world_label(source)), config,
                              source=source, **sampling)
    return make_experiment(tasks, planners, runs=1, seed=seed, config=config,
                           path_runs=1, description=f"random tasks: {', '.join(worlds)}")


# --------------------------------------------------------------------------- one episode

def _path_polyline(trace) -> list[list[float]]:
    """Flown path every ``PATH_SAMPLE_S`` seconds plus the final pose, ``[[x, y], …]`` (m)."""
    picks = np.searchsorted(trace.t, np.arange(0.0, trace.t[-1], PATH_SAMPLE_S))
    picks = np.unique(np.append(picks, len(trace.t) - 1))
    return [[round(float(trace.x[i]), 3), round(float(trace.y[i]), 3)] for i in picks]


def run_episode_spec(spec: EpisodeSpec) -> tuple[dict, list | None]:
    """Fly one episode; returns its store row and its path (or None).

    Any exception of the world, planner or simulation is caught and recorded as outcome
    ``"error"`` with its message, so one failing episode never loses the others.
    """
    task = spec.task
    row = {
        "experiment_id": spec.experiment_id, "planner": spec.planner, "world": task.label,
        "world_source": task.world, "task_id": task.task_id, "run": spec.run,
        "seed": spec.seed, "start_x": task.start.x, "start_y": task.start.y,
        "start_yaw": task.start.yaw, "goal_x": task.goal[0], "goal_y": task.goal[1],
        "shortest_path_m": (spec.shortest_path_m if math.isfinite(spec.shortest_path_m)
                            else None),
        "extra": json.dumps(task.extra, sort_keys=True),
        "params": json.dumps(spec.config.to_dict(), sort_keys=True),
    }
    started = time.perf_counter()
    path = None
    try:
        world = _world(task.world, spec.world_fingerprint or None)
        episode = run_episode(world, make_planner(spec.planner, spec.config),
                              spec.config, np.random.default_rng(spec.seed), start=task.start,
                              goal=task.goal, record=spec.record_path)
    except Exception as exc:  # recorded, not raised: the experiment goes on
        row.update(outcome="error", reached=0, collided=0,
                   message=f"{type(exc).__name__}: {exc}"[:1000])
    else:
        row.update(episode.stats.row())
        if episode.trace is not None:
            path = _path_polyline(episode.trace)
    row["wall_s"] = time.perf_counter() - started
    return row, path


# --------------------------------------------------------------------------- running

def run_experiment(experiment: Experiment, store, *, executor: Executor | None = None,
                   resume: bool = False,
                   on_result: Callable[[dict], None] | None = None) -> int:
    """Run the episodes of ``experiment`` not yet in ``store``; returns how many ran.

    Parameters
    ----------
    experiment : Experiment
        An experiment that ``store`` holds under the id of an older sonarnav is
        continued under that id (``Experiment.match_store``).
    store : ResultStore
        Each finished episode is committed before ``on_result`` is called.
    executor : concurrent.futures.Executor, optional
        None runs serially in this process.
    resume : bool
        Skip episodes already stored. Without it, an experiment that already has rows in
        the store is refused (``StoreError``) so that nothing is overwritten.
    on_result : callable, optional
        Called with each stored row (e.g. to advance a progress bar). An exception it
        raises (including ``KeyboardInterrupt``) stops the run; stored rows are kept.
    """
    eid = experiment.match_store(store)
    store.claim(eid)
    try:
        return _run_claimed(experiment, store, executor, resume, on_result)
    finally:
        store.release(eid)


def _run_claimed(experiment: Experiment, store, executor: Executor | None, resume: bool,
                 on_result: Callable[[dict], None] | None) -> int:
    """``run_experiment`` once this process holds the experiment's claim."""
    eid = experiment.experiment_id
    done = store.finished(eid)
    if done and not resume:
        raise StoreError(f"results DB {store.path} already holds {len(done)} episodes of "
                         f"experiment {eid}; add --resume to continue it or choose another "
                         "--db")
    store.register(eid, **experiment.definition())
    todo = [s for s in experiment.specs() if s.key not in done]

    def finish(result) -> None:
        row, path = result
        store.add(row, path)
        if on_result is not None:
            on_result(row)

    if executor is None:
        for spec in todo:
            finish(run_episode_spec(spec))
        return len(todo)
    futures = [executor.submit(run_episode_spec, spec) for spec in todo]
    stored = 0
    try:
        for future in as_completed(futures):
            finish(future.result())
            stored += 1
    except BrokenProcessPool as exc:
        raise ExperimentError(
            f"a worker process died after {stored} of {len(todo)} episodes of experiment "
            f"{eid}; the finished ones are stored, run again with --resume") from exc
    finally:
        for future in futures:
            future.cancel()
    return len(todo)


# --------------------------------------------------------------------------- executors

class ExecutorError(ValueError):
    """An executor that cannot be started: a bad worker count or Dask address."""


def default_workers() -> int:
    """Number of local worker processes by default: every core."""
    return os.cpu_count() or 1


def _init_worker(parent_pid: int) -> None:
    """Worker initializer: Ctrl-C is handled by the parent, which stops the workers; and
    a worker ends itself within ``PARENT_POLL_S`` once the parent process is gone (even
    when it was killed with SIGKILL and could stop nobody)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(parent_pid,), daemon=True,
                     name="sonarnav-parent-watch").start()


PARENT_POLL_S = 0.5


def _exit_with_parent(parent_pid: int) -> None:
    while True:
        time.sleep(PARENT_POLL_S)
        try:
            os.kill(parent_pid, 0)
        except ProcessLookupError:
            os._exit(1)
        except PermissionError:  # the pid was reused by another user's process
            os._exit(1)


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Stop running workers at once (their unfinished episodes are simply not stored)."""
    stop = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if stop is not None:
        stop()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()


@contextmanager
def open_executor(workers: int | None = None, dask: str | None = None):
    """An executor for ``run_experiment`` (a context manager).

    Parameters
    ----------
    workers : int, optional
        Local worker processes (default: every core); 1 means serial (yields None). With
        ``dask="local"``, the number of LocalCluster workers.
    dask : str, optional
        ``"local"`` to start a ``distributed.LocalCluster``, or a scheduler address such as
        ``"tcp://10.0.0.5:8786"``. Needs the optional extra ``sonarnav[dask]``; the
        workers must have sonarnav installed and see the same map files.
    """
    if workers is not None and workers < 1:
        raise ExecutorError(f"--workers must be >= 1, got {workers}")
    if dask is not None:
        with _dask_executor(dask, workers) as executor:
            yield executor
        return
    n = workers or default_workers()
    if n == 1:
        yield None
        return
    pool = ProcessPoolExecutor(max_workers=n, initializer=_init_worker,
                               initargs=(os.getpid(),),
                               mp_context=multiprocessing.get_context("forkserver"))
    try:
        yield pool
    except BaseException:
        _terminate(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@contextmanager
def _dask_executor(address: str, workers: int | None):
    try:  # optional extra, and slow to import: only when --dask is asked for
        from distributed import Client, LocalCluster
    except ImportError:
        raise ExecutorError("--dask needs the optional Dask extra: pip install "
                            "'sonarnav[dask]'") from None
    cluster = None
    try:
        if address == "local":
            cluster = LocalCluster(n_workers=workers or default_workers(),
                                   threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.ERROR)
            client = Client(cluster)
        else:
            client = Client(address, timeout="5s")
    except Exception as exc:
        if cluster is not None:
            cluster.close()
        raise ExecutorError(f"cannot reach the Dask scheduler at {address!r} "
                            f"({type(exc).__name__}: {exc}); give tcp://HOST:PORT of a "
                            "running scheduler or 'local'") from None
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
