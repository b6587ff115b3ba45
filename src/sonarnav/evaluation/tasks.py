"""Navigation tasks for Monte Carlo experiments: random start/goal pairs, tasks CSV files,
and the truth-map free space used to check them and to measure the shortest path.

A ``Task`` is one start pose and goal in one world. Random tasks (thesis §5, "a Monte
Carlo method was used in selecting starting and ending locations") are drawn so that

* start and goal have clearance ≥ r_obs + margin, with r_obs = r_quadrotor + r_buffer
  (eq. 4.8), so neither lies inside the enlarged obstacles every VFH+ planner avoids;
* they are at least ``min_separation_m`` apart (default half the shorter side of the
  world) so that every task crosses the course;
* a collision-free path exists for the vehicle disc on the truth map (``FreeSpace``);
* the start heading is uniform in (−π, π], rounded to 0.1° (so that a replay with
  ``sonarnav fly --start X Y YAW_DEG`` is exact).

Everything is deterministic given the ``numpy.random.Generator`` passed in.

Tasks CSV files have the columns ``world,start_x,start_y,start_yaw,goal_x,goal_y``
(metres, ``start_yaw`` in radians); ``world`` is a built-in world name or a map path
relative to the CSV file. An optional ``task_id`` column names the tasks; every other
column is carried into the results unchanged (numbers parsed as numbers).

A ``Benchmark`` is a published task set with its own rules: ``BENCHMARKS["barn"]`` is
the 50 BARN worlds shipped with sonarnav, flown as the BARN Challenge rules say (goal
radius 1 m, 100 s).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import GridGeometry, Pose
from sonarnav.jit import kernel
from sonarnav.safeload import InputError, read_text
from sonarnav.world import World, barn_tasks_path

TASK_COLUMNS = ("world", "start_x", "start_y", "start_yaw", "goal_x", "goal_y")
MAP_SUFFIXES = (".yaml", ".yml", ".txt", ".pgm", ".png")


class TaskError(ValueError):
    """A task, tasks file or sampling request that cannot be used; the message says why."""


@dataclass(frozen=True)
class Benchmark:
    """A published task set and the rules it is flown by: the ``tasks`` CSV, the goal
    radius ``goal_tolerance_m`` (m) and the ``time_limit_s`` (s) of an episode."""

    name: str
    tasks: Path
    goal_tolerance_m: float
    time_limit_s: float
    about: str


BENCHMARKS = {
    "barn": Benchmark("barn", barn_tasks_path(), 1.0, 100.0,
                      "the 50 BARN worlds shipped with sonarnav, BARN Challenge rules"),
}


def world_label(world: str) -> str:
    """Short name of a world for tables: the built-in name, or a map file's stem."""
    path = Path(world)
    if path.suffix.lower() in MAP_SUFFIXES or len(path.parts) > 1:
        return path.stem
    return world


@dataclass(frozen=True)
class Task:
    """One navigation task.

    world : built-in world name or map path, exactly what ``worlds.load_world`` accepts.
    start : start pose (m, m, rad). goal : goal position ``(x, y)`` (m).
    task_id : unique within an experiment. extra : columns carried into the results.
    origin : where the task came from (for error messages), e.g. ``"tasks.csv, row 3"``.
    """

    world: str
    start: Pose
    goal: tuple[float, float]
    task_id: str
    extra: dict = field(default_factory=dict)
    origin: str = ""

    @property
    def label(self) -> str:
        """The world's short name (``world_label``)."""
        return world_label(self.world)


# --------------------------------------------------------------------------- free space

_KNIGHT = [(2, 1), (1, 2), (-1, 2), (-2, 1), (-2, -1), (-1, -2), (1, -2), (2, -1)]
_KING = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]


def _shifted(mask: np.ndarray, dx: int, dy: int) -> np.ndarray:
    """``out[iy, ix] = mask[iy + dy, ix + dx]``, False beyond the edges."""
    out = np.zeros_like(mask)
    h, w = mask.shape
    if abs(dx) >= w or abs(dy) >= h:
        return out
    out[max(0, -dy):h - max(0, dy), max(0, -dx):w - max(0, dx)] = \
        mask[max(0, dy):h - max(0, -dy), max(0, dx):w - max(0, -dx)]
    return out


CLEARANCE_CAP_M = 2.0   # FreeSpace.clearance is exact below this distance (m)


class FreeSpace:
    """Where the vehicle disc fits on the truth map, as a 16-connected grid graph.

    A cell is free when the truth clearance at its centre exceeds ``radius_m`` (the truth
    occupancy inflated by the vehicle radius). Cells connect to their 8 neighbours and to
    the 8 knight-move cells (the latter only when both cells the move crosses are free),
    so grid path lengths exceed the true shortest path by at most ~3 % (16-connected
    grid), plus up to one cell at each end. A knight move's cells are also joined through
    the two cells it crosses, so the connected components are those of the 8-neighbour
    grid (``scipy.ndimage.label``); the graph itself is built only when a shortest path
    is asked for.

    Parameters
    ----------
    world : World
        Ground truth (``clearance`` is evaluated at the cell centres).
    radius_m : float
        Vehicle radius r_quadrotor (m).
    resolution_m : float, optional
        Cell side (m); default ``max(world resolution, 0.1 m)`` to keep searches cheap.
    cap_m : float
        ``clearance`` is exact below this distance (m) and ``cap_m`` above it (far from
        obstacles the exact value costs more and no test needs it); at least
        ``radius_m``.

    Attributes
    ----------
    geometry : GridGeometry
        The search grid, covering ``world.bounds``.
    xc, yc : ndarray, shape (H·W,)
        Cell centres (m), flat in ``iy * W + ix`` order.
    clearance : ndarray, shape (H, W)
        ``min(truth clearance, cap_m)`` (m) at each cell centre.
    free : ndarray of bool, shape (H, W)
        ``clearance > radius_m``.
    component : ndarray of int, shape (H·W,)
        Connected-component label of each free cell (0 for cells that are not free).
    """

    def __init__(self, world: World, radius_m: float, resolution_m: float | None = None,
                 cap_m: float = CLEARANCE_CAP_M):
        res = resolution_m or max(world.geometry.resolution, 0.1)
        self.radius_m = float(radius_m)
        self.cap_m = max(float(cap_m), self.radius_m)
        self.geometry = GridGeometry.covering(*world.bounds, res)
        h, w = self.geometry.shape
        iy, ix = np.divmod(np.arange(h * w), w)
        self.xc, self.yc = self.geometry.cell_to_world(ix, iy)
        self.clearance = np.asarray(world.clearance_below(self.xc, self.yc, self.cap_m),
                                    dtype=float).reshape(h, w)
        self.free = self.clearance > self.radius_m
        labels, _ = ndimage.label(self.free, structure=np.ones((3, 3), dtype=bool))
        self.component = labels.ravel()

    @cached_property
    def graph(self) -> csr_matrix:
        """Edge lengths (m) between free cells, shape (H·W, H·W) (built on first use)."""
        free, (h, w), res = self.free, self.geometry.shape, self.geometry.resolution
        index = np.arange(h * w).reshape(h, w)
        rows, cols, weights = [], [], []
        for dx, dy in _KING + _KNIGHT:
            ok = free & _shifted(free, dx, dy)
            if abs(dx) + abs(dy) == 3:  # knight move: both crossed cells must be free
                sx, sy = (int(np.sign(dx)), 0) if abs(dx) == 2 else (0, int(np.sign(dy)))
                ok &= _shifted(free, sx, sy) & _shifted(free, dx - sx, dy - sy)
            src = index[ok]
            rows.append(src)
            cols.append(src + dy * w + dx)
            weights.append(np.full(src.size, detmath.hypot(dx, dy) * res))
        return csr_matrix((np.concatenate(weights), (np.concatenate(rows),
                                                     np.concatenate(cols))), shape=(h * w,) * 2)

    def cell_index(self, x: float, y: float) -> int | None:
        """Flat index of the cell containing ``(x, y)`` (m), None outside the grid."""
        ix, iy = self.geometry.world_to_cell(x, y)
        if not self.geometry.contains_cell(ix, iy):
            return None
        return int(iy) * self.geometry.width + int(ix)

    def connected(self, a, b) -> bool:
        """True if free cells containing points ``a`` and ``b`` (m) are joined by a path."""
        ia, ib = self.cell_index(*a), self.cell_index(*b)
        if ia is None or ib is None or not (self.free.flat[ia] and self.free.flat[ib]):
            return False
        return bool(self.component[ia] == self.component[ib])

    def shortest_path(self, start, goal) -> np.ndarray | None:
        """The cell centres (N, 2, m) of the shortest free path from the cell of
        ``start`` to that of ``goal``; None if there is none."""
        i0, i1 = self.cell_index(*start), self.cell_index(*goal)
        if i0 is None or i1 is None or not (self.free.flat[i0] and self.free.flat[i1]):
            return None
        _, predecessors = dijkstra(self.graph, indices=[i0], return_predecessors=True)
        before = predecessors[0]
        if i1 != i0 and before[i1] < 0:
            return None
        cells = [i1]
        while cells[-1] != i0:
            cells.append(int(before[cells[-1]]))
        cells.reverse()
        return np.column_stack([self.xc[cells], self.yc[cells]])

    def shortest_path_m(self, start, goal, tolerance_m: float = 0.0) -> float:
        """Length (m) of the shortest free path from ``start`` until within ``tolerance_m``
        of ``goal`` (the goal circle an episode ends on); ``math.inf`` if there is none."""
        i0 = self.cell_index(*start)
        if i0 is None or not self.free.flat[i0]:
            return math.inf
        inside = detmath.hypot_array(self.xc - goal[0], self.yc - goal[1]) <= tolerance_m
        i_goal = self.cell_index(*goal)
        if i_goal is not None:
            inside[i_goal] = True
        if not inside.any():
            return math.inf
        best = float(np.min(dijkstra(self.graph, indices=[i0])[0][inside]))
        return best + detmath.hypot(start[0] - self.xc[i0], start[1] - self.yc[i0])


# --------------------------------------------------------------------------- sampling

@kernel
def goal_choices(component, xc, yc, s: int, separation: float):
    """Indices ``i`` (ascending) with ``component[i] == component[s]`` and
    ``hypot(xc[i] − xc[s], yc[i] − yc[s]) >= separation`` (m): the goals a start ``s`` may
    take, in one pass over the candidates (what the NumPy expression of the same test
    gives, without its full-size temporaries)."""
    out = np.empty(component.size, dtype=np.int64)
    n = 0
    for i in range(component.size):
        if (component[i] == component[s]
                and detmath.hypot(xc[i] - xc[s], yc[i] - yc[s]) >= separation):
            out[n] = i
            n += 1
    return out[:n]


def sample_tasks(world: World, n: int, rng: np.random.Generator, config: Config, *,
                 source: str | None = None, margin_m: float = 0.5,
                 min_separation_m: float | None = None, free: FreeSpace | None = None,
                 max_attempts: int = 200) -> list[Task]:
    """Draw ``n`` random start/goal tasks in ``world`` (thesis §5 Monte Carlo).

    Parameters
    ----------
    world : World
        Ground truth.
    n : int
        Number of tasks.
    rng : numpy.random.Generator
        The only source of randomness.
    config : Config
        Gives r_obs = ``vehicle.radius_m + planner.r_buffer_m`` (m) and the vehicle radius.
    source : str, optional
        What ``load_world`` needs to load the world again (default ``world.name``).
    margin_m : float
        Start and goal clearance must be at least r_obs + margin_m (m).
    min_separation_m : float, optional
        Minimum start–goal distance (m); default half the shorter side of the world.
    free : FreeSpace, optional
        Precomputed free space for the vehicle radius (built here if omitted).
    max_attempts : int
        Start positions tried per task before giving up with ``TaskError``.
    """
    if n < 1:
        raise TaskError(f"number of tasks must be >= 1, got {n!r}")
    source = source or world.name
    r_obs = config.vehicle.radius_m + config.planner.r_buffer_m
    needed = r_obs + margin_m
    free = free or FreeSpace(world, config.vehicle.radius_m,
                             cap_m=max(CLEARANCE_CAP_M, needed))
    if free.cap_m < needed:
        raise TaskError(f"sample_tasks: the free space given is exact only below "
                        f"{free.cap_m:g} m of clearance; these tasks need {needed:g} m "
                        f"(build it with FreeSpace(..., cap_m={needed:g}))")
    separation = (0.5 * min(world.size_m) if min_separation_m is None
                  else float(min_separation_m))
    candidates = np.flatnonzero(free.clearance.ravel() >= needed)
    if candidates.size < 2:
        raise TaskError(f"world {world.name!r} has no free space with clearance >= "
                        f"{r_obs + margin_m:.2f} m for random tasks")
    xc, yc = free.xc[candidates], free.yc[candidates]
    comp = free.component[candidates]
    tasks: list[Task] = []
    for i in range(n):
        for _ in range(max_attempts):
            s = int(rng.integers(candidates.size))
            ok = goal_choices(comp, xc, yc, s, separation)
            if ok.size:
                g = int(rng.choice(ok))
                yaw = math.radians(round(float(rng.uniform(-180.0, 180.0)), 1))
                tasks.append(Task(source, Pose(round(xc[s], 3), round(yc[s], 3), yaw),
                                  (round(float(xc[g]), 3), round(float(yc[g]), 3)),
                                  f"{world_label(source)}#{i:03d}",
                                  origin=f"random task {i} of world {world.name!r}"))
                break
        else:
            raise TaskError(f"world {world.name!r}: no start/goal pair at least "
                            f"{separation:.1f} m apart is connected for the vehicle after "
                            f"{max_attempts} tries; lower the separation")
    return tasks


# --------------------------------------------------------------------------- tasks CSV

def _parse_value(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_tasks_csv(path: str | Path) -> list[Task]:
    """Read a tasks CSV (columns ``TASK_COLUMNS``; see the module docstring).

    Raises ``TaskError`` naming the file, row (1 = first data row) and column of the
    first problem: a missing column, an empty or non-numeric value, a duplicate task id.
    """
    path = Path(path)
    try:
        text = read_text(path, "tasks file").removeprefix("\ufeff")   # a BOM is fine
    except InputError as exc:
        raise TaskError(str(exc)) from None
    reader = csv.DictReader(text.splitlines())
    header = [c.strip() for c in (reader.fieldnames or [])]
    missing = [c for c in TASK_COLUMNS if c not in header]
    if missing:
        raise TaskError(f"tasks file {path}: missing column(s) {', '.join(missing)}; the "
                        f"header must contain {','.join(TASK_COLUMNS)}")
    reader.fieldnames = header
    extra_columns = [c for c in header if c not in TASK_COLUMNS and c != "task_id"]
    tasks: list[Task] = []
    seen: dict[str, int] = {}
    for row_no, row in enumerate(reader, start=1):
        where = f"tasks file {path}, row {row_no} (line {reader.line_num})"
        if None in row or any(row[c] is None for c in header):
            raise TaskError(f"{where}: expected {len(header)} fields, "
                            f"got a different number")
        numbers = {}
        for column in TASK_COLUMNS[1:]:
            value = row[column].strip()
            try:
                numbers[column] = float(value)
            except ValueError:
                numbers[column] = math.nan
            if not math.isfinite(numbers[column]):
                raise TaskError(f"{where}, column {column}: {value!r} is not a finite number "
                                "(metres; start_yaw in radians)")
        world = row["world"].strip()
        if not world:
            raise TaskError(f"{where}, column world: empty; give a built-in world name or a "
                            "map path relative to the tasks file")
        if (path.parent / world).exists():
            world = str((path.parent / world).resolve())
        task_id = (row.get("task_id") or "").strip() or f"{world_label(world)}:{row_no}"
        if task_id in seen:
            raise TaskError(f"{where}, column task_id: {task_id!r} repeats row {seen[task_id]}")
        seen[task_id] = row_no
        tasks.append(Task(
            world, Pose(numbers["start_x"], numbers["start_y"], numbers["start_yaw"]),
            (numbers["goal_x"], numbers["goal_y"]), task_id,
            extra={c: _parse_value(row[c].strip()) for c in extra_columns}, origin=where))
    if not tasks:
        raise TaskError(f"tasks file {path} has a header but no task rows")
    return tasks


def write_tasks_csv(path: str | Path, tasks: list[Task], *,
                    extra_columns: tuple[str, ...] = ()) -> Path:
    """Write ``tasks`` as a tasks CSV that ``read_tasks_csv`` reads back.

    Columns: ``task_id``, ``TASK_COLUMNS`` (positions in m rounded to mm, ``start_yaw`` in
    rad), then ``extra_columns`` from each task's ``extra`` (empty where a task lacks
    one). ``world`` is written as the tasks hold it (a map path relative to the CSV, or a
    built-in name). Returns ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["task_id", *TASK_COLUMNS, *extra_columns])
        for task in tasks:
            writer.writerow([task.task_id, task.world, f"{task.start.x:.3f}",
                             f"{task.start.y:.3f}", f"{task.start.yaw:.6f}",
                             f"{task.goal[0]:.3f}", f"{task.goal[1]:.3f}",
                             *(task.extra.get(c, "") for c in extra_columns)])
    return path
