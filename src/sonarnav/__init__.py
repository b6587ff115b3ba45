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

from importlib.metadata import PackageNotFoundError, version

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


def __getattr__(name: str):
    """Import the public names lazily, so ``import sonarnav.geometry`` stays light."""
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'sonarnav' has no attribute {name!r}")
