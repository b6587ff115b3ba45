"""Built-in worlds (shape-world YAML files shipped in this folder) and world loading.

* ``fig3-1`` (demo): the mapping demonstration of thesis figure 3.1.
* Behaviour scenarios of thesis figures 5.1–5.12 (kind ``scenario``): ``unstructured``,
  ``room``, ``three-walls``, ``close-quarters``, ``perpendicular-wall``, ``long-wall``.
* Monte Carlo courses of figure 5.13 / table 5.1 (kind ``course``): ``course-a`` …
  ``course-d``.
* 50 worlds of the BARN benchmark (kind ``barn``): ``barn-0``, ``barn-6``, … ``barn-294``,
  ROS maps in ``data/barn/`` (Perille, Truong, Xiao, Stone, "Benchmarking Metric Ground
  Navigation", SSRR 2020; MIT licence, ``data/barn/LICENSE``), each with the benchmark's
  start and goal (``data/barn/tasks.csv``).

The thesis describes but does not dimension these environments; the geometry here is
drawn from its descriptions (see each file's ``description``). Every passage meant to be
flown is at least 1.3 m wide and every doorway at least 1.4 m (vehicle radius 0.27 m,
obstacles enlarged by r_obs = 0.42 m in the planner); starts and goals have at least
0.6 m of clearance.

``load_world`` also reads files: a ROS map YAML (it has an ``image`` key), a shape-world
YAML, or an ASCII ``.txt`` map (``#`` obstacle, ``.`` free) at 0.05 m per character.
"""

from __future__ import annotations

import csv
import difflib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

from sonarnav.geometry import Pose
from sonarnav.safeload import InputError, load_yaml, read_text
from sonarnav.world.mapio import ROS_MAP_KEYS, read_ascii_map, read_ros_map
from sonarnav.world.shapes import (
    build_shape_world,
    parse_shape_world,
    read_shape_world,
    shape_world_from_doc,
)
from sonarnav.world.truth import DEFAULT_RESOLUTION_M, World, WorldError

BUILTIN = ("fig3-1", "unstructured", "room", "three-walls", "close-quarters",
           "perpendicular-wall", "long-wall", "course-a", "course-b", "course-c", "course-d")
ASCII_RESOLUTION_M = DEFAULT_RESOLUTION_M
BARN_PREFIX = "barn-"


@dataclass(frozen=True)
class WorldInfo:
    """Summary of a built-in world (read from its file without rasterising it)."""

    name: str
    kind: str
    size_m: tuple[float, float]
    start: Pose | None
    goal: tuple[float, float] | None
    description: str = ""


def _data(*parts: str) -> Path:
    return Path(str(resources.files(__package__).joinpath("data", *parts)))


def barn_tasks_path() -> Path:
    """The tasks CSV of the BARN worlds: one task per world, the benchmark's start and
    goal, with its ``optimal_path_m`` and ``cylinders`` columns."""
    return _data("barn", "tasks.csv")


@lru_cache(maxsize=1)
def _barn_tasks() -> dict[str, tuple[Pose, tuple[float, float]]]:
    """``{name: (start, goal)}`` of the BARN worlds, in the order of their tasks file."""
    with barn_tasks_path().open(newline="", encoding="utf-8") as f:
        return {row["world"]: (Pose(float(row["start_x"]), float(row["start_y"]),
                                    float(row["start_yaw"])),
                               (float(row["goal_x"]), float(row["goal_y"])))
                for row in csv.DictReader(f)}


def builtin_names() -> tuple[str, ...]:
    """Every built-in world: the thesis's eleven (``BUILTIN``), then the BARN worlds."""
    return BUILTIN + tuple(_barn_tasks())


def _unknown_world(name: str) -> str:
    """"unknown world …; did you mean …? (accepted: …)", the BARN worlds summarised."""
    close = difflib.get_close_matches(name, builtin_names(), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    barn = tuple(_barn_tasks())
    return (f"unknown world {name!r}: not a built-in world and no such file{hint} "
            f"(built-in: {', '.join(BUILTIN)}, {barn[0]} … {barn[-1]} ({len(barn)} BARN "
            "worlds); files: ROS map or shape-world YAML, ASCII .txt)")


def builtin_path(name: str) -> Path:
    """Path of the data file of the built-in world ``name`` (a BARN world's map YAML)."""
    if name in BUILTIN:
        return _data(f"{name}.yaml")
    if name in _barn_tasks():
        return _data("barn", f"world_{name.removeprefix(BARN_PREFIX)}.yaml")
    raise ValueError(_unknown_world(name))


def _barn_world(name: str) -> World:
    start, goal = _barn_tasks()[name]
    ros_map = read_ros_map(builtin_path(name))
    return World(ros_map.obstacles(), ros_map.geometry, name=name, kind="barn",
                 start=start, goal=goal,
                 description=f"BARN benchmark world {name.removeprefix(BARN_PREFIX)}: a "
                             "corridor of 0.15 m cylinders")


def list_worlds() -> list[WorldInfo]:
    """The built-in worlds in thesis order (demo, six scenarios, four courses), then the
    BARN worlds."""
    infos = []
    for name in BUILTIN:
        spec = parse_shape_world(builtin_path(name))
        infos.append(WorldInfo(name, spec.kind, spec.size_m, spec.start, spec.goal,
                               spec.description))
    for name in _barn_tasks():
        world = _barn_world(name)
        infos.append(WorldInfo(name, world.kind, world.size_m, world.start, world.goal,
                               world.description))
    return infos


def load_world(name_or_path: str | Path) -> World:
    """Load a built-in world by name, or a world file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A name from ``builtin_names()``, or a path to a ROS map YAML (with ``image``), a
        shape-world YAML, or an ASCII ``.txt`` map (0.05 m per character).

    Raises
    ------
    ValueError
        An unknown name (the message lists the accepted names) or a file that cannot be
        read (``WorldError``, naming the file and key).
    """
    if isinstance(name_or_path, str) and name_or_path in BUILTIN:
        return read_shape_world(builtin_path(name_or_path))
    if isinstance(name_or_path, str) and name_or_path in _barn_tasks():
        return _barn_world(name_or_path)
    path = Path(name_or_path)
    if not path.is_file():
        raise ValueError(_unknown_world(str(name_or_path)))
    suffix = path.suffix.lower()
    if suffix not in (".yaml", ".yml", ".txt"):
        raise WorldError(f"{path}: unsupported world file type {path.suffix!r} "
                         f"(accepted: .yaml, .yml, .txt)")
    try:
        text = read_text(path, "world file")
        if suffix == ".txt":
            occupied, geometry = read_ascii_map(text, ASCII_RESOLUTION_M, source=str(path))
            return World(occupied, geometry, name=path.stem)
        doc = load_yaml(text, str(path))
    except InputError as exc:
        raise WorldError(str(exc)) from None
    except WorldError:
        raise
    except ValueError as exc:  # the grid's own limits (GridGeometry)
        raise WorldError(f"{path}: {exc}") from None
    # a ROS map is recognised by any of its keys, so one without 'image' says so
    if isinstance(doc, dict) and set(map(str, doc)) & set(ROS_MAP_KEYS):
        ros_map = read_ros_map(path)
        return World(ros_map.obstacles(), ros_map.geometry, name=path.stem)
    return build_shape_world(shape_world_from_doc(doc, path), path)   # parsed once
