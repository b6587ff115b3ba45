"""Suites of generated indoor worlds with tasks the vehicle can fly.

``indoor_tasks`` chooses start/goal pairs in one world on the truth free space
(``FreeSpace`` for the vehicle radius), so every task is reachable, and

* start and goal have clearance ≥ r_obs + ``margin_m`` (r_obs = r_quadrotor + r_buffer,
  eq. 4.8), like ``sample_tasks``, and lie at least ``min_separation_m`` apart;
* a share of the tasks (``detour_share``) has a *detour* — the shortest path over the
  straight line — of at least ``min_detour``: goals in rooms whose door faces away,
  behind a wall, down another corridor. Each task records its ``detour``, its shortest
  path ``path_m`` and ``away_m``, how much farther from the goal (straight line) the
  shortest path goes than the start is: > 0 when the route must first move away from the
  goal.

``generate_suite`` draws ``count`` worlds per family from one seed (world ``k`` of family
``f`` from ``SeedSequence([seed, family index, k])``, so adding worlds or families does not
change the others) and ``write_suite`` writes them as ROS maps with a tasks CSV that
``sonarnav montecarlo --tasks`` runs directly.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse.csgraph import dijkstra

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.evaluation.tasks import (
    CLEARANCE_CAP_M,
    FreeSpace,
    Task,
    TaskError,
    write_tasks_csv,
)
from sonarnav.geometry import Pose
from sonarnav.world import World
from sonarnav.world.generate import FAMILIES, generate_world
from sonarnav.world.mapio import occupancy_to_pixels, write_ros_map

TASK_EXTRA_COLUMNS = ("family", "seed", "detour", "path_m", "away_m")
MIN_DETOUR = 1.3        # least shortest-path / straight-line ratio of a detour task


def _away_m(free: FreeSpace, predecessors: np.ndarray, s: int, g: int) -> float:
    """How much farther from goal cell ``g`` (straight line, m) the shortest path from
    ``s`` gets than ``s`` itself is, walking the ``predecessors`` of a Dijkstra from ``s``;
    0 when every step of it gets closer."""
    xg, yg = free.xc[g], free.yc[g]
    d0 = detmath.hypot(free.xc[s] - xg, free.yc[s] - yg)
    worst, i = 0.0, g
    while i != s and i >= 0:
        worst = max(worst, detmath.hypot(free.xc[i] - xg, free.yc[i] - yg) - d0)
        i = int(predecessors[i])
    return worst


def indoor_tasks(world: World, n: int, rng: np.random.Generator, config: Config, *,
                 source: str, margin_m: float = 0.2, detour_share: float = 0.5,
                 min_detour: float = MIN_DETOUR, min_separation_m: float = 3.0,
                 max_attempts: int = 50, extra: dict | None = None) -> list[Task]:
    """Choose ``n`` reachable tasks in ``world``, a share of them with a detour.

    Parameters
    ----------
    world : World
        Ground truth.
    n : int
        Number of tasks (≥ 1).
    rng : numpy.random.Generator
        The only source of randomness.
    config : Config
        Gives the vehicle radius r_quadrotor and r_obs (m).
    source : str
        What the tasks name as their world (a map path relative to the tasks CSV).
    margin_m : float
        Start and goal clearance ≥ r_obs + margin_m (m).
    detour_share : float
        Share of the tasks (rounded, first) whose detour is ≥ ``min_detour``; the others
        take any reachable goal.
    min_detour : float
        Least shortest-path / straight-line ratio of a detour task.
    min_separation_m : float
        Least straight-line start–goal distance (m).
    max_attempts : int
        Starts tried per task before ``TaskError``.
    extra : dict, optional
        Columns given to every task (e.g. family, seed) before the measured ones.

    Returns
    -------
    list of Task
        ``task_id`` ``"<world name>#<i>"``; ``extra`` holds ``detour``, ``path_m`` (m)
        and ``away_m`` (m).
    """
    if n < 1:
        raise TaskError(f"number of tasks must be >= 1, got {n!r}")
    if not 0.0 <= detour_share <= 1.0:
        raise TaskError(f"detour_share must be in [0, 1], got {detour_share!r}")
    needed = config.r_obs_m + margin_m
    free = FreeSpace(world, config.vehicle.radius_m, cap_m=max(CLEARANCE_CAP_M, needed))
    candidates = np.flatnonzero(free.clearance.ravel() >= needed)
    if candidates.size < 2:
        raise TaskError(f"world {world.name!r} has no free space with clearance >= "
                        f"{needed:.2f} m for tasks")
    n_detour = round(detour_share * n)
    tasks: list[Task] = []
    for i in range(n):
        for _ in range(max_attempts):
            s = int(candidates[rng.integers(candidates.size)])
            dist, pred = (a[0] for a in dijkstra(free.graph, indices=[s],
                                                  return_predecessors=True))
            straight = detmath.hypot_array(free.xc[candidates] - free.xc[s],
                                free.yc[candidates] - free.yc[s])
            ok = np.isfinite(dist[candidates]) & (straight >= min_separation_m)
            if i < n_detour:
                ok &= dist[candidates] >= min_detour * straight
            if ok.any():
                g = int(rng.choice(candidates[ok]))
                break
        else:
            raise TaskError(f"world {world.name!r}: no start/goal pair {min_separation_m:g} m "
                            f"apart{' with a detour' if i < n_detour else ''} found after "
                            f"{max_attempts} starts")
        start = (round(float(free.xc[s]), 3), round(float(free.yc[s]), 3))
        goal = (round(float(free.xc[g]), 3), round(float(free.yc[g]), 3))
        path_m = free.shortest_path_m(start, goal)
        yaw = math.radians(round(float(rng.uniform(-180.0, 180.0)), 1))
        tasks.append(Task(source, Pose(*start, yaw), goal, f"{world.name}#{i}",
                          extra={**(extra or {}),
                                 "detour": round(path_m / detmath.hypot(goal[0] - start[0],
                                                                   goal[1] - start[1]), 3),
                                 "path_m": round(path_m, 3),
                                 "away_m": round(_away_m(free, pred, s, g), 3)},
                          origin=f"task {i} of world {world.name!r}"))
    return tasks


@dataclass(frozen=True)
class SuiteWorld:
    """One generated world and its tasks. ``family`` is the generator's family;
    ``seed`` the suite seed it was drawn from; ``index`` its number in the family."""

    world: World
    tasks: list[Task]
    family: str
    seed: int
    index: int

    @property
    def map_name(self) -> str:
        """File name of its ROS map YAML (relative to the tasks CSV)."""
        return f"{self.world.name}.yaml"


def generate_suite(families: Sequence[str], seed: int, count: int, config: Config, *,
                   tasks_per_world: int = 5, detour_share: float = 0.5
                   ) -> Iterator[SuiteWorld]:
    """Yield ``count`` worlds of every family in ``families`` with their tasks.

    World ``k`` of family ``f`` is drawn from ``SeedSequence([seed, FAMILIES.index(f), k])``
    (its first spawned generator draws the world, the second the tasks) and named
    ``"<f>-<seed>-<k>"`` (k with three digits).

    Raises
    ------
    ValueError
        An unknown family, ``count`` or ``tasks_per_world`` below 1, a negative seed.
    """
    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        raise ValueError(f"unknown world family {unknown[0]!r} "
                         f"(accepted: {', '.join(FAMILIES)})")
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    for family in families:
        for k in range(count):
            world_rng, task_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(
                [seed, FAMILIES.index(family), k]).spawn(2))
            name = f"{family}-{seed}-{k:03d}"
            world = generate_world(family, world_rng, radius_m=config.vehicle.radius_m,
                                   name=name)
            tasks = indoor_tasks(world, tasks_per_world, task_rng, config,
                                 source=f"{name}.yaml", detour_share=detour_share,
                                 extra={"family": family, "seed": seed})
            yield SuiteWorld(world, tasks, family, seed, k)


def write_suite_world(out: Path, item: SuiteWorld) -> Path:
    """Write the world of ``item`` as a trinary ROS map (PGM, at the world's resolution,
    ``RESOLUTION_M`` for generated worlds) in ``out``; returns the YAML path."""
    occupancy = np.where(item.world.occupied, 100, 0).astype(np.int8)
    return write_ros_map(out / item.map_name, occupancy_to_pixels(occupancy),
                         item.world.geometry)


def write_suite_tasks(path: Path, items: Sequence[SuiteWorld]) -> Path:
    """Write the tasks of every world in ``items`` as one tasks CSV (with ``task_id``
    and ``TASK_EXTRA_COLUMNS``)."""
    return write_tasks_csv(path, [t for item in items for t in item.tasks],
                           extra_columns=TASK_EXTRA_COLUMNS)
