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

Executors. ``None`` runs episodes in this process; a ``WorkerPool`` (``open_executor``'s
local processes) keeps warm workers for the life of the pool, ships them episodes in
chunks and streams every finished episode back; any other ``concurrent.futures.Executor``
(a Dask cluster's, ``distributed.Client.get_executor``) gets one task per episode. In
every case each finished episode is committed to the ``ResultStore`` by this process
before the next result is awaited, so an interruption loses only the episodes still
running.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import math
import multiprocessing
import os
import queue
import signal
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor
from concurrent.futures import wait as futures_wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import NoReturn

import numpy as np

from sonarnav.config import Config
from sonarnav.evaluation.failures import failure_kind
from sonarnav.evaluation.store import StoreError
from sonarnav.evaluation.tasks import FreeSpace, Task, TaskError, sample_tasks, world_label
from sonarnav.geometry import Pose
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


def _time_limit_only(spec: EpisodeSpec, world, stats) -> tuple[str, float]:
    """The outcome and flight time (s) of the episode with the time limit as its only
    end besides reaching the goal and colliding (the BARN protocol): the episode's own
    unless the no-progress rule ended it ("trapped"), which is then flown again, the
    same flight to that moment, without the rule. A slow honest detour (reached later)
    and a stall (the time limit) are then told apart."""
    if stats.outcome != "trapped":
        return stats.outcome, stats.time_s
    sim = spec.config.sim
    # the rule's window as long as the time limit: it cannot end the flight earlier
    config = spec.config.replace(sim=dataclasses.replace(sim,
                                                         trapped_time_s=sim.time_limit_s))
    again = run_episode(world, make_planner(spec.planner, config), config,
                        np.random.default_rng(spec.seed), start=spec.task.start,
                        goal=spec.task.goal, record=False).stats
    # no progress over the whole time limit is the time limit
    return ("timeout" if again.outcome == "trapped" else again.outcome), again.time_s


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
        ending = _time_limit_only(spec, world, episode.stats)
        assert episode.final is not None
        failure = failure_kind(episode.outcome, world, episode.grid, episode.final.xy,
                               task.goal, spec.config.vehicle.radius_m)
    except Exception as exc:  # recorded, not raised: the experiment goes on
        row.update(outcome="error", reached=0, collided=0, failure="error",
                   message=f"{type(exc).__name__}: {exc}"[:1000])
    else:
        row.update(episode.stats.row())
        row["time_limit_outcome"], row["time_limit_time_s"] = ending
        row["failure"] = failure
        if episode.trace is not None:
            path = _path_polyline(episode.trace)
    row["wall_s"] = time.perf_counter() - started
    return row, path


# --------------------------------------------------------------------------- running

def run_experiment(experiment: Experiment, store, *,
                   executor: WorkerPool | Executor | None = None, resume: bool = False,
                   on_result: Callable[[dict], None] | None = None) -> int:
    """Run the episodes of ``experiment`` not yet in ``store``; returns how many ran.

    Parameters
    ----------
    experiment : Experiment
        An experiment that ``store`` holds under the id of an older sonarnav is
        continued under that id (``Experiment.match_store``).
    store : ResultStore
        Each finished episode is committed before ``on_result`` is called.
    executor : WorkerPool or concurrent.futures.Executor, optional
        None runs serially in this process; ``open_executor`` gives the others.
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


def _run_claimed(experiment: Experiment, store, executor: WorkerPool | Executor | None,
                 resume: bool, on_result: Callable[[dict], None] | None) -> int:
    """``run_experiment`` once this process holds the experiment's claim."""
    eid = experiment.experiment_id
    done = store.finished(eid)
    if done and not resume:
        raise StoreError(f"results DB {store.path} already holds {len(done)} episodes of "
                         f"experiment {eid}; add --resume to continue it or choose another "
                         "--db")
    store.register(eid, **experiment.definition())
    todo = [s for s in experiment.specs() if s.key not in done]
    stored = 0

    def finish(result) -> None:
        nonlocal stored
        row, path = result
        store.add(row, path)
        stored += 1
        if on_result is not None:
            on_result(row)

    def died(exc: BaseException) -> ExperimentError:
        return ExperimentError(
            f"a worker process died after {stored} of {len(todo)} episodes of experiment "
            f"{eid}{f' ({exc})' if isinstance(exc, WorkerDied) else ''}; the finished ones "
            "are stored, run again with --resume")

    if executor is None:
        for spec in todo:
            finish(run_episode_spec(spec))
        return len(todo)
    # longest first (the shortest path is the best guess of a flight's length), so that
    # the workers end together on short ones; the rows do not depend on the order
    todo.sort(key=lambda s: -s.shortest_path_m if math.isfinite(s.shortest_path_m)
              else -math.inf)
    if isinstance(executor, WorkerPool):
        try:
            executor.run(todo, finish)
        except WorkerDied as exc:
            raise died(exc) from exc
        return len(todo)
    # a few episodes per worker submitted at a time, not all of them: a cluster is not
    # flooded with tasks, and an interrupted run has only those few to cancel
    pending, window = deque(todo), 2 * _slots(executor) + 2
    futures: set = set()
    try:
        while pending or futures:
            while pending and len(futures) < window:
                futures.add(executor.submit(run_episode_spec, pending.popleft()))
            done, futures = futures_wait(futures, return_when=FIRST_COMPLETED)
            for future in done:
                finish(future.result())
    except BrokenProcessPool as exc:
        raise died(exc) from exc
    finally:
        for future in futures:
            future.cancel()
    return len(todo)


def _slots(executor: Executor) -> int:
    """How many episodes ``executor`` runs at once: its processes, or the threads of
    the Dask cluster behind distributed's ``ClientExecutor`` (at the start of a run)."""
    client = getattr(executor, "_client", None)
    if client is not None:
        with suppress(Exception):
            return max(1, sum(client.nthreads().values()))
    return getattr(executor, "_max_workers", None) or default_workers()


# --------------------------------------------------------------------------- workers

class ExecutorError(ValueError):
    """An executor that cannot be started: a bad worker count or Dask address."""


class WorkerDied(RuntimeError):
    """A worker process of a ``WorkerPool`` ended during a run (its episodes in flight
    are lost; the finished ones were handed on)."""


WARM_PLANNERS = ("vfh", "vfh-plus", "vfh-star")   # warmed by default: the thesis's and the CLI's
WARM_WORLD = "room"
WARM_UP_S = 1.0          # simulated seconds of each warm-up flight
PARENT_POLL_S = 0.25     # a worker checks this often that the process it serves is alive
CHUNK_MAX = 8            # episodes shipped to a worker at once, at most


def default_workers() -> int:
    """Number of local worker processes by default: every core."""
    return os.cpu_count() or 1


def warm_up(planners: Sequence[str] = WARM_PLANNERS) -> None:
    """Load the compiled kernels into this process before its first episode: a short
    flight (``WARM_UP_S``) of each of ``planners`` in a small built-in world, so that Numba
    reads them from its disk cache now (or compiles them, after an install) rather than
    in the middle of a timed experiment. A planner that cannot fly here is skipped: its
    first episode loads its kernels instead."""
    config = Config().with_overrides([f"sim.time_limit_s={WARM_UP_S}"])
    world = load_world(WARM_WORLD)
    for name in planners:
        with suppress(Exception):
            run_episode(world, make_planner(name, config), config, np.random.default_rng(0),
                        start=Pose(1.0, 1.0, 0.0), goal=(3.0, 3.0))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # the pid was reused by another user's process
        return False
    return True


def _exit_with_parent(parent_pid: int, parent_of_mine: int) -> None:
    """End this worker process within ``PARENT_POLL_S`` of the process it serves.

    A thread of the worker watches, rather than the kernel (``PR_SET_PDEATHSIG``) or the
    parent: the parent cannot stop anybody when it is killed with SIGKILL; the kernel's
    parent-death signal is Linux-only and fires when the *thread* that started the
    worker ends, and Dask starts workers from a helper thread of its own; and a pipe
    that reads EOF when the parent exits stays open while any other child of the parent
    inherited its write end. ``os.getppid()`` changes the moment the process that
    started this one exits (the worker is re-parented), even when that process is left
    a zombie and its pid still answers ``kill(pid, 0)``, and it cannot be fooled by a
    reused pid; ``parent_of_mine`` is that process (``parent_pid`` itself for a Dask
    worker, the forkserver, which exits with ``parent_pid``, for a pool worker)."""
    def watch() -> None:
        while True:
            if os.getppid() != parent_of_mine or not _alive(parent_pid):
                os._exit(1)
            time.sleep(PARENT_POLL_S)

    threading.Thread(target=watch, daemon=True, name="sonarnav-parent-watch").start()


def _pool_worker(conn: Connection, parent_pid: int, planners: tuple[str, ...]) -> None:
    """A ``WorkerPool`` process: warm up, then fly the chunks of episodes it is sent,
    sending back each finished episode at once.

    Messages to the parent: ``("more", None)`` asks for a chunk (once warm, then when
    the last episode of a chunk starts, so the next chunk is there when it ends);
    ``("row", result)`` is one finished episode (``run_episode_spec``); ``("failed",
    text)`` an exception outside any episode, after which the worker ends. ``None``
    from the parent, or its end, ends the worker."""
    # Ctrl-C goes to the whole process group: the parent handles it and stops us
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _exit_with_parent(parent_pid, os.getppid())
    warm_up(planners)
    # a thread takes in what the parent sends at once, so that the parent never waits on
    # a full pipe while this worker waits to send it a row
    inbox: queue.SimpleQueue = queue.SimpleQueue()

    def receive() -> None:
        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                message = None
            inbox.put(message)
            if message is None:
                return

    threading.Thread(target=receive, daemon=True, name="sonarnav-inbox").start()
    try:
        conn.send(("more", None))
        while (chunk := inbox.get()) is not None:
            for i, spec in enumerate(chunk):
                if i == len(chunk) - 1:
                    conn.send(("more", None))
                conn.send(("row", run_episode_spec(spec)))
    except BaseException as exc:
        with suppress(Exception):
            conn.send(("failed", f"{type(exc).__name__}: {exc}"))
        raise


@dataclass(eq=False)
class _Worker:
    process: multiprocessing.process.BaseProcess
    conn: Connection
    hungry: bool = False      # asked for a chunk that it has not been sent


class WorkerPool:
    """Local worker processes for ``run_experiment``, started once and kept warm for
    every experiment run on the pool (``open_executor(workers=N)`` with N ≥ 2).

    * Start-up costs once per pool, not per episode or experiment, and runs in the
      background: the constructor returns at once (the caller builds its tasks
      meanwhile). The processes are forked by a forkserver that has imported sonarnav
      (``set_forkserver_preload``), so the imports are paid once, and each worker flies
      ``warm_up(planners)`` to load the compiled kernels before its first episode.
    * Episodes are shipped in chunks (at most ``CHUNK_MAX``, fewer as the run nears
      its end so the workers finish together), and a worker asks for its next chunk as
      it starts the last episode of the current one.
    * Every finished episode is sent back at once and handed to the caller, which stores
      it: an interrupted run loses only the episodes in flight, one per worker.
    * Workers ignore Ctrl-C (the parent stops them) and end within ``PARENT_POLL_S`` of
      the parent, even when it is killed (``_exit_with_parent``).

    Use as a context manager, or call ``close()``.
    """

    def __init__(self, workers: int, *, planners: Sequence[str] = WARM_PLANNERS):
        if workers < 1:
            raise ExecutorError(f"--workers must be >= 1, got {workers}")
        self.workers = workers
        self.planners = tuple(planners)
        self._members: list[_Worker] = []
        self._failure: BaseException | None = None
        self._starter: threading.Thread | None = None
        self._in_flight = 0   # episodes sent to the workers and not yet back
        self._start()

    def _start(self) -> None:
        self._members, self._failure = [], None
        self._starter = threading.Thread(target=self._spawn, daemon=True,
                                         name="sonarnav-pool-start")
        self._starter.start()

    def _spawn(self) -> None:
        try:
            context = multiprocessing.get_context("forkserver")
            # imported once by the forkserver, then shared by every worker it forks
            # (no effect if this process already runs a forkserver: its workers import it)
            context.set_forkserver_preload([__name__])
            for _ in range(self.workers):
                ours, theirs = context.Pipe(duplex=True)
                process = context.Process(target=_pool_worker, daemon=True,
                                          name="sonarnav-worker",
                                          args=(theirs, os.getpid(), self.planners))
                process.start()
                theirs.close()
                self._members.append(_Worker(process, ours))
        except BaseException as exc:  # handed to the thread that uses the pool
            self._failure = exc

    def _started(self) -> list[_Worker]:
        if self._starter is None:   # aborted: start afresh
            self._start()
        assert self._starter is not None
        self._starter.join()
        if self._failure is not None:
            raise ExecutorError(f"cannot start {self.workers} worker processes "
                                f"({type(self._failure).__name__}: {self._failure})")
        return self._members

    @property
    def pids(self) -> list[int]:
        """Process ids of the workers (once started)."""
        return [m.process.pid for m in self._started() if m.process.pid is not None]

    def wait_ready(self) -> None:
        """Block until every worker has warmed up and waits for episodes."""
        members = self._started()
        try:
            while not all(m.hungry for m in members):
                self._receive(members, lambda result: None)
        except BaseException:
            self._abort()
            raise

    def run(self, specs: Sequence[EpisodeSpec], finish: Callable[[tuple], None]) -> None:
        """Fly ``specs`` on the workers, calling ``finish(run_episode_spec(spec))`` in
        this thread as each one ends (in any order). ``WorkerDied`` if a worker ends;
        an exception of ``finish`` (or Ctrl-C) stops the workers at once, and the pool
        starts new ones for its next run."""
        members = self._started()
        pending = deque(specs)
        try:
            while pending or self._in_flight:
                for member in members:
                    if member.hungry and pending:
                        size = max(1, min(CHUNK_MAX, len(pending) // (2 * len(members))))
                        chunk = [pending.popleft() for _ in range(min(size, len(pending)))]
                        try:
                            member.conn.send(chunk)
                        except OSError:   # it ended after asking (a broken pipe)
                            self._died(member, finish)
                        member.hungry = False
                        self._in_flight += len(chunk)
                self._receive(members, finish)
        except BaseException:
            self._abort()
            raise

    def _receive(self, members: list[_Worker], finish: Callable[[tuple], None]) -> None:
        """Wait for the workers and handle every message that has come in; a worker
        that has ended (its pipe closed or its process gone) raises ``WorkerDied`` once
        what it sent before is handled."""
        by_conn = {id(m.conn): m for m in members}
        by_sentinel = {m.process.sentinel: m for m in members}
        for ready in wait([*(m.conn for m in members), *by_sentinel]):
            if isinstance(ready, int):
                member = by_sentinel[ready]
            else:
                member = by_conn[id(ready)]
                if self._handle(member, finish):
                    continue
            self._died(member, finish)

    def _died(self, member: _Worker, finish: Callable[[tuple], None]) -> NoReturn:
        """``member`` has ended: handle what it sent before, then raise ``WorkerDied``."""
        while self._handle(member, finish):
            pass
        member.process.join(PARENT_POLL_S)
        raise WorkerDied(f"exit status {member.process.exitcode}")

    def _handle(self, member: _Worker, finish: Callable[[tuple], None]) -> bool:
        """Handle one message of ``member``; False if there is none or its pipe is
        closed."""
        try:
            if not member.conn.poll():
                return False
            kind, payload = member.conn.recv()
        except (EOFError, OSError):
            return False
        if kind == "more":
            member.hungry = True
        elif kind == "row":
            self._in_flight -= 1
            finish(payload)
        else:
            raise WorkerDied(f"worker {member.process.pid} failed: {payload}")
        return True

    def _abort(self) -> None:
        """Stop every worker now; the next run starts new ones."""
        if self._starter is not None:
            self._starter.join()
        for member in self._members:
            member.process.kill()
        for member in self._members:
            member.process.join()
            member.conn.close()
        self._members, self._starter, self._in_flight = [], None, 0

    def close(self) -> None:
        """Let idle workers end, and stop the others (a warm-up still running)."""
        if self._starter is None:
            return
        self._starter.join()
        for member in self._members:
            with suppress(OSError):
                member.conn.send(None)
        deadline = time.monotonic() + 1.0
        for member in self._members:
            member.process.join(max(0.0, deadline - time.monotonic()))
        self._abort()

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --------------------------------------------------------------------------- executors

@contextmanager
def open_executor(workers: int | None = None, dask: str | None = None, *,
                  planners: Sequence[str] = WARM_PLANNERS) -> Iterator[
                      WorkerPool | Executor | None]:
    """An executor for ``run_experiment`` (a context manager); run any number of
    experiments on it, one after the other.

    Parameters
    ----------
    workers : int, optional
        Local worker processes (default: every core): a ``WorkerPool``; 1 means serial
        (yields None). With ``dask="local"``, the number of LocalCluster workers.
    dask : str, optional
        ``"local"`` to start a ``distributed.LocalCluster``, or a scheduler address such as
        ``"tcp://10.0.0.5:8786"``. Needs the optional extra ``sonarnav[dask]``; the
        workers must have sonarnav installed and see the same map files.
    planners : sequence of str
        The planners whose kernels the local workers (pool or LocalCluster) load as they
        start (``warm_up``); others load on their first episode.
    """
    if workers is not None and workers < 1:
        raise ExecutorError(f"--workers must be >= 1, got {workers}")
    if dask is not None:
        with _dask_executor(dask, workers, planners) as executor:
            yield executor
        return
    n = workers or default_workers()
    if n == 1:
        yield None
        return
    with WorkerPool(n, planners=planners) as pool:
        yield pool


# The Dask workers of ``--dask local`` find here the process they serve and what to warm
DASK_PARENT_ENV = "SONARNAV_DASK_PARENT_PID"
DASK_PLANNERS_ENV = "SONARNAV_DASK_WARM_PLANNERS"


def dask_setup(worker) -> None:
    """Dask worker preload (``--preload sonarnav.evaluation.experiment``): warm up the
    kernels before the worker takes tasks. A worker of the LocalCluster that
    ``open_executor`` starts also ignores Ctrl-C (its parent closes the cluster) and ends
    with its parent process, even one killed with SIGKILL (``_exit_with_parent``)."""
    parent = os.environ.get(DASK_PARENT_ENV)
    if parent:
        with suppress(ValueError):   # signals are set from the main thread only
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        _exit_with_parent(int(parent), int(parent))
        # the scheduler lives in the parent: a heartbeat it does not answer means the
        # parent is closing the cluster (or gone, and the worker with it)
        logging.getLogger("distributed.worker").addFilter(_HeartbeatAtShutdown())
    planners = os.environ.get(DASK_PLANNERS_ENV)
    warm_up(planners.split(",") if planners else WARM_PLANNERS)


class _HeartbeatAtShutdown(logging.Filter):
    """Drops the one record a worker may log as its cluster closes (see
    ``_quiet_shutdown``)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith(
            "Failed to communicate with scheduler during heartbeat")


class _CancelledAtShutdown(logging.Filter):
    """Drops tornado's "Exception in callback" record for an episode cancelled as an
    interrupted run closes its Dask client: distributed's ``ClientExecutor`` waits on
    each task with ``_result(raiseit=False)``, which still raises
    ``FutureCancelledError`` for a cancelled one, and tornado logs that with a traceback
    although the cancel was ours and the run says what it kept."""

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        return not (exc is not None
                    and type(exc).__name__ == "FutureCancelledError")


def _stop_heartbeat(dask_worker) -> None:
    dask_worker.periodic_callbacks["heartbeat"].stop()


def _quiet_shutdown(client) -> None:
    """Stop the heartbeats of our LocalCluster's workers before it closes.

    A worker heartbeats its scheduler every 0.5 s or so. When the cluster closes, each
    nanny asks its worker to stop; the worker stops its heartbeat timer, but a heartbeat
    already sent keeps waiting for the scheduler's answer, and the worker then closes
    its connections under it: distributed logs "Failed to communicate with scheduler
    during heartbeat" with a traceback. The scheduler lives in this process, so on a
    loaded machine (this process slow to answer) that happens often. Stopped first, while
    the scheduler still answers, no heartbeat is in flight when the workers close; should
    one still be (``client.run`` may not reach a busy worker in time), the filter each of
    our workers installs at start (``dask_setup``) drops the message."""
    with suppress(Exception):
        client.run(_stop_heartbeat)


@contextmanager
def _dask_executor(address: str, workers: int | None, planners: Sequence[str]):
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
                                   dashboard_address=None, silence_logs=logging.ERROR,
                                   preload=[__name__],
                                   env={DASK_PARENT_ENV: str(os.getpid()),
                                        DASK_PLANNERS_ENV: ",".join(planners)})
            client = Client(cluster)
        else:
            client = Client(address, timeout="5s")
    except Exception as exc:
        if cluster is not None:
            cluster.close()
        raise ExecutorError(f"cannot reach the Dask scheduler at {address!r} "
                            f"({type(exc).__name__}: {exc}); give tcp://HOST:PORT of a "
                            "running scheduler or 'local'") from None
    callbacks, cancelled = logging.getLogger("tornado.application"), _CancelledAtShutdown()
    callbacks.addFilter(cancelled)
    try:
        yield client.get_executor(pure=False)
    finally:
        if cluster is not None:
            _quiet_shutdown(client)
        client.close()
        if cluster is not None:
            cluster.close()
        callbacks.removeFilter(cancelled)
