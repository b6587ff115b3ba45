"""sonarnav: sonar certainty-grid mapping and Vector Field Histogram navigation of a
quadrotor at constant altitude (VFF, VFH, VFH+, VFH*).

Quick start::

    import numpy as np
    from sonarnav import Config, load_world, make_planner, run_episode

    world = load_world("long-wall")
    config = Config()
    episode = run_episode(world, make_planner("vfh-star", config), config,
                          np.random.default_rng(0))
    print(episode.outcome, episode.time_s)
"""

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the real names for type checkers; at run time __getattr__ loads them
    from sonarnav.config import Config as Config
    from sonarnav.config import ConfigError as ConfigError
    from sonarnav.geometry import Pose as Pose
    from sonarnav.planning import make_planner as make_planner
    from sonarnav.planning import planner_names as planner_names
    from sonarnav.sim import Episode as Episode
    from sonarnav.sim import Trace as Trace
    from sonarnav.sim import run_episode as run_episode
    from sonarnav.world import list_worlds as list_worlds
    from sonarnav.world import load_world as load_world

try:
    __version__ = version("sonarnav")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

_EXPORTS = {
    "Config": "sonarnav.config", "ConfigError": "sonarnav.config",
    "Pose": "sonarnav.geometry",
    "make_planner": "sonarnav.planning", "planner_names": "sonarnav.planning",
    "Episode": "sonarnav.sim", "Trace": "sonarnav.sim", "run_episode": "sonarnav.sim",
    "list_worlds": "sonarnav.world", "load_world": "sonarnav.world",
}
__all__ = [*sorted(_EXPORTS), "__version__"]


def __getattr__(name: str) -> Any:
    """Import the public names lazily, so ``import sonarnav.geometry`` stays light."""
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'sonarnav' has no attribute {name!r}")
