"""Ground-truth worlds: occupancy grids with exact clearance, shape worlds, ROS and ASCII
map files, and the built-in worlds of the thesis."""

from sonarnav.world.builtin import (
    WorldInfo,
    barn_tasks_path,
    builtin_names,
    builtin_path,
    list_worlds,
    load_world,
)
from sonarnav.world.truth import DEFAULT_RESOLUTION_M, KINDS, World, WorldError

__all__ = ["DEFAULT_RESOLUTION_M", "KINDS", "World", "WorldError", "WorldInfo",
           "barn_tasks_path", "builtin_names", "builtin_path", "list_worlds", "load_world"]
