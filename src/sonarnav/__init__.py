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
import importlib.util
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from importlib.metadata import PackageNotFoundError, version
from types import ModuleType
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



# Gymnasium: `gymnasium.make("sonarnav/SonarNav-v0")` works once sonarnav is imported, in
# either order, without importing gymnasium here: registered now if gymnasium is loaded,
# else by a one-shot import hook right after gymnasium's own module has run. Nothing more
# is imported for it (neither gymnasium nor the environment) until then; without
# gymnasium installed it costs one spec lookup. `sonarnav.envs` registers the same way.
_GYMNASIUM_ENV_ID = "sonarnav/SonarNav-v0"


def _register_gymnasium_env(gymnasium: ModuleType) -> None:
    """Register ``sonarnav/SonarNav-v0`` with the loaded ``gymnasium`` (once)."""
    if _GYMNASIUM_ENV_ID not in gymnasium.registry:
        gymnasium.register(id=_GYMNASIUM_ENV_ID,
                           entry_point="sonarnav.envs.sonarnav_env:SonarNavEnv")


class _GymnasiumHook:
    """A ``sys.meta_path`` finder: finds gymnasium as the finders after it do, with a
    loader that registers the environment once the module has run."""

    searching = False

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> ModuleSpec | None:
        if fullname != "gymnasium" or self.searching:
            return None
        self.searching = True                 # a finder may itself look gymnasium up
        try:
            for finder in sys.meta_path:
                find = getattr(finder, "find_spec", None)
                if finder is not self and find is not None and \
                        (spec := find(fullname, path, target)) is not None:
                    break
            else:
                return None
        finally:
            self.searching = False
        if hasattr(spec.loader, "exec_module"):
            spec.loader = _RegisteringLoader(spec.loader, self)
        return spec


class _RegisteringLoader:
    """Gymnasium's own loader, then the registration; the hook is then removed."""

    def __init__(self, loader: Any, hook: _GymnasiumHook) -> None:
        self.loader, self.hook = loader, hook

    def __getattr__(self, name: str) -> Any:
        return getattr(self.loader, name)

    def create_module(self, spec: ModuleSpec) -> ModuleType | None:
        return self.loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        module.__loader__ = self.loader                    # the module keeps no trace
        if module.__spec__ is not None:
            module.__spec__.loader = self.loader
        self.loader.exec_module(module)
        if self.hook in sys.meta_path:
            sys.meta_path.remove(self.hook)
        _register_gymnasium_env(module)


if (_gymnasium := sys.modules.get("gymnasium")) is not None:
    if hasattr(_gymnasium, "register"):          # not while gymnasium is being imported
        _register_gymnasium_env(_gymnasium)
elif importlib.util.find_spec("gymnasium") is not None:
    sys.meta_path.insert(0, _GymnasiumHook())
