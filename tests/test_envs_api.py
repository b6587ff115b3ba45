"""The Gymnasium environment's front door: the id registered by ``import sonarnav`` in
either import order (and nothing imported for it until then), ``make`` with its default
wrappers warning of nothing, and actions that are not 2 finite numbers refused before the
simulator moves."""

import math
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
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


# ---------------------------------------------------------------- actions

BAD_ACTIONS = [[math.nan, 0.0], np.array([0.0, np.inf], np.float32), [-math.inf, 1.0],
               [0.5, 0.5, 0.5], [[0.5, 0.5]], 0.5, [], None, "ab", [1j, 0.0],
               [1.0, [2.0, 3.0]], {"turn": 0.0, "speed": 1.0}]


@pytest.mark.parametrize("action", BAD_ACTIONS, ids=repr)
def test_a_bad_action_is_refused_before_the_simulator_moves(action):
    env = gymnasium.make(envs.ENV_ID, world="room", config=FAST)
    twin = gymnasium.make(envs.ENV_ID, world="room", config=FAST)
    env.reset(seed=3)
    twin.reset(seed=3)
    ahead = np.array([0.2, 1.0], np.float32)
    env.step(ahead)
    twin.step(ahead)
    sim = env.unwrapped.sim
    before = (sim.tick, sim.state, env.unwrapped.decision)
    with pytest.raises(ValueError, match=r"^action must be .*2 finite numbers \[turn, speed\]"):
        env.step(action)
    assert (sim.tick, sim.state, env.unwrapped.decision) == before      # nothing changed
    # the episode goes on as if the bad action had never come, bit for bit
    for _ in range(3):
        got, want = env.step(ahead), twin.step(ahead)
        for key in got[0]:
            np.testing.assert_array_equal(got[0][key], want[0][key])
        assert got[1:4] == want[1:4]
    env.reset(seed=3)                                                   # and after reset
    env.step(ahead)


def test_checked_action_keeps_finite_values_and_command_from_action_refuses_nan():
    np.testing.assert_array_equal(envs.checked_action((1, -3)), [1.0, -3.0])
    assert envs.checked_action(np.array([0.25, 0.5], np.float32)).dtype == np.float64
    with pytest.raises(ValueError, match="action must be"):
        envs.command_from_action([math.nan, 0.0], 0.0, Config().vehicle, 0.2)


def test_a_driven_env_ignores_the_action():
    env = envs.PlannerPolicy(gymnasium.make(envs.ENV_ID, world="room", config=FAST), "vfh")
    env.reset(seed=0)
    env.step([math.nan, math.nan])                  # ignored: the planner decides
    env.unwrapped.step(None)
