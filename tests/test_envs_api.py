"""The Gymnasium environment's front door: the id registered by ``import sonarnav`` in
either import order (and nothing imported for it until then), and ``make`` with its
default wrappers warning of nothing."""

import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

import sonarnav
from sonarnav import Config

gymnasium = pytest.importorskip("gymnasium")
envs = pytest.importorskip("sonarnav.envs")
from gymnasium.wrappers import PassiveEnvChecker  # noqa: E402

SRC = Path(sonarnav.__file__).resolve().parents[1]
FAST = Config().with_overrides(["sim.time_limit_s=20"])


def _python(code: str) -> list[str]:
    """Run ``code`` in a fresh interpreter; the lines it printed."""
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


# ---------------------------------------------------------------- registration


@pytest.mark.parametrize("imports", ["import sonarnav, gymnasium",
                                     "import gymnasium, sonarnav",
                                     "import sonarnav.envs, gymnasium"])
def test_import_sonarnav_registers_the_id_in_either_order(imports):
    out = _python(f"""
        {imports}
        env = gymnasium.make("sonarnav/SonarNav-v0", world="room")
        print(type(env.unwrapped).__name__, env.spec.entry_point)
    """)
    assert out == ["SonarNavEnv", "sonarnav.envs.sonarnav_env:SonarNavEnv"]


def test_with_only_gymnasium_imported_the_module_prefix_imports_sonarnav():
    # Gymnasium >= 1.0 imports nothing for an unknown namespace ("sonarnav/…" alone is
    # NamespaceNotFound); "module:id" imports the module first
    out = _python("""
        import gymnasium
        env = gymnasium.make("sonarnav:sonarnav/SonarNav-v0", world="room")
        print(type(env.unwrapped).__name__)
    """)
    assert out == ["SonarNavEnv"]


def test_import_sonarnav_imports_neither_gymnasium_nor_the_environment():
    out = _python("""
        import sys
        import sonarnav
        print("gymnasium" in sys.modules, "sonarnav.envs" in sys.modules)
        import gymnasium
        print("sonarnav/SonarNav-v0" in gymnasium.registry, "sonarnav.envs" in sys.modules)
        # the hook is gone and gymnasium keeps its own loader
        print(any(type(f).__name__ == "_GymnasiumHook" for f in sys.meta_path),
              type(gymnasium.__loader__).__name__, type(gymnasium.__spec__.loader).__name__)
    """)
    assert out == ["False", "False", "True", "False", "False", "SourceFileLoader",
                   "SourceFileLoader"]


def test_without_gymnasium_import_sonarnav_sets_no_hook():
    out = _python(f"""
        import sys
        sys.path = [p for p in sys.path if "-packages" not in p] + [{str(SRC)!r}]
        import importlib.util
        print(importlib.util.find_spec("gymnasium") is None)
        import sonarnav
        print(any(type(f).__name__ == "_GymnasiumHook" for f in sys.meta_path),
              sonarnav.__name__)
    """)
    assert out == ["True", "False", "sonarnav"]


@pytest.mark.parametrize("observation", ["dict"])
def test_make_with_its_default_wrappers_warns_of_nothing(observation):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        form = {} if observation == "dict" else {"observation": observation}
        env = gymnasium.make(envs.ENV_ID, world="room", config=FAST, **form)
        assert isinstance(env.env, PassiveEnvChecker)      # the checker runs on reset, step
        env.reset(seed=0)
        for _ in range(3):
            env.step(env.action_space.sample())
        env.reset(seed=1)
        env.step(env.action_space.sample())
        env.close()
