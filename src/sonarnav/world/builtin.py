"""Built-in worlds (shape-world YAML files shipped in this folder) and world loading.

* ``fig3-1`` (demo): the mapping demonstration of thesis figure 3.1.
* Behaviour scenarios of thesis figures 5.1–5.12 (kind ``scenario``): ``unstructured``,
  ``room``, ``three-walls``, ``close-quarters``, ``perpendicular-wall``, ``long-wall``.
* Monte Carlo courses of figure 5.13 / table 5.1 (kind ``course``): ``course-a`` …
  ``course-d``.

The thesis describes but does not dimension these environments; the geometry here is
drawn from its descriptions (see each file's ``description``). Every passage meant to be
flown is at least 1.3 m wide and every doorway at least 1.4 m (vehicle radius 0.27 m,
obstacles enlarged by r_obs = 0.42 m in the planner); starts and goals have at least
0.6 m of clearance.

``load_world`` also reads files: a ROS map YAML (it has an ``image`` key), a shape-world
YAML, or an ASCII ``.txt`` map (``#`` obstacle, ``.`` free) at 0.05 m per character.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from sonarnav.geometry import Pose
from sonarnav.safeload import InputError, load_yaml, read_text
from sonarnav.world.mapio import ROS_MAP_KEYS, read_ascii_map, read_ros_map
from sonarnav.world.shapes import parse_shape_world, read_shape_world
from sonarnav.world.truth import DEFAULT_RESOLUTION_M, World, WorldError

BUILTIN = ("fig3-1", "unstructured", "room", "three-walls", "close-quarters",
           "perpendicular-wall", "long-wall", "course-a", "course-b", "course-c", "course-d")
ASCII_RESOLUTION_M = DEFAULT_RESOLUTION_M


@dataclass(frozen=True)
class WorldInfo:
    """Summary of a built-in world (read from its file without rasterising it)."""

    name: str
    kind: str
    size_m: tuple[float, float]
    start: Pose | None
    goal: tuple[float, float] | None
    description: str = ""


def builtin_path(name: str) -> Path:
    """Path of the data file of the built-in world ``name``."""
    if name not in BUILTIN:
        raise ValueError(f"unknown built-in world {name!r} (accepted: {', '.join(BUILTIN)})")
    return Path(str(resources.files(__package__).joinpath("data", f"{name}.yaml")))


def list_worlds() -> list[WorldInfo]:
    """The built-in worlds in thesis order: demo, six scenarios, four courses."""
    infos = []
    for name in BUILTIN:
        spec = parse_shape_world(builtin_path(name))
        infos.append(WorldInfo(name, spec.kind, spec.size_m, spec.start, spec.goal,
                               spec.description))
    return infos


def load_world(name_or_path: str | Path) -> World:
    """Load a built-in world by name, or a world file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A name from ``BUILTIN``, or a path to a ROS map YAML (with ``image``), a
        shape-world YAML, or an ASCII ``.txt`` map (0.05 m per character).

    Raises
    ------
    ValueError
        An unknown name (the message lists the accepted names) or a file that cannot be
        read (``WorldError``, naming the file and key).
    """
    if isinstance(name_or_path, str) and name_or_path in BUILTIN:
        return read_shape_world(builtin_path(name_or_path))
    path = Path(name_or_path)
    if not path.is_file():
        raise ValueError(f"unknown world {str(name_or_path)!r}: not a built-in name "
                         f"(accepted: {', '.join(BUILTIN)}) and no such file")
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
    return read_shape_world(path)
