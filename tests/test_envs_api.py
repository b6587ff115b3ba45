"""The Gymnasium environment's front door: the id registered by ``import sonarnav`` in
either import order (and nothing imported for it until then), ``make`` with its default
wrappers warning of nothing, actions that are not 2 finite numbers refused before the
simulator moves, constructor arguments checked by type and value, and the image form of
the observation."""

import math
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

import sonarnav
from sonarnav import Config, load_world

gymnasium = pytest.importorskip("gymnasium")
envs = pytest.importorskip("sonarnav.envs")
from gymnasium.utils.env_checker import check_env  # noqa: E402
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


@pytest.mark.parametrize("observation", ["dict", "image"])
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


# ---------------------------------------------------------------- constructor arguments

BAD_ARGUMENTS = [
    ({"world": 123}, TypeError, r"world must be a built-in world name .* or a World, "
                                r"got int 123"),
    ({"world": b"room"}, TypeError, r"world must be .*got bytes"),
    ({"world": "roon"}, ValueError, r"unknown world 'roon'.*did you mean 'room'\?"),
    ({"world": "no/such/map.yaml"}, ValueError, r"unknown world 'no/such/map.yaml'"),
    ({"config": "x.toml"}, ValueError, r"config 'x.toml' is neither a preset nor a config "
                                       r"file \(accepted: a Config, a preset name"),
    ({"config": "thesis-literl"}, ValueError, r"did you mean the preset 'thesis-literal'\?"),
    ({"config": 3.5}, TypeError, r"config must be a Config, .*got float 3.5"),
    ({"config": {"sim": {"time_limt_s": 5}}}, ValueError,
     r"config: unknown key in group 'sim' 'time_limt_s'; did you mean 'time_limit_s'"),
    ({"config": {"simm": {}}}, ValueError, r"config: unknown config group 'simm'"),
    ({"render_mode": "rgb-array"}, ValueError, r"render_mode must be one of None, "
                                               r"'rgb_array', got 'rgb-array'; did you "
                                               r"mean 'rgb_array'\?"),
    ({"observation": "img"}, ValueError, r"observation must be one of 'dict', 'image', "
                                         r"got 'img'; did you mean 'image'\?"),
    ({"observation": None}, ValueError, r"observation must be one of"),
    ({"progress_weight": "1"}, TypeError, r"progress_weight must be a finite number >= 0, "
                                          r"got str"),
    ({"progress_weight": True}, TypeError, r"progress_weight must be a finite number"),
    ({"collision_penalty": -1}, ValueError, r"collision_penalty must be a finite number >= 0"),
    ({"success_bonus": math.nan}, ValueError, r"success_bonus must be a finite number >= 0"),
    ({"success_bonus": math.inf}, ValueError, r"success_bonus must be a finite number >= 0"),
]


@pytest.mark.parametrize(("kwargs", "error", "message"), BAD_ARGUMENTS,
                         ids=[next(iter(k)) + "=" + repr(v) for k, _, _ in BAD_ARGUMENTS
                              for v in k.values()])
def test_a_wrong_argument_names_itself_and_what_is_accepted(kwargs, error, message):
    with pytest.raises(error, match=message):
        envs.SonarNavEnv(**({"world": "room"} | kwargs))
    with warnings.catch_warnings(), pytest.raises(error, match=message):
        warnings.simplefilter("ignore")     # gymnasium's own word on an unknown render_mode
        gymnasium.make(envs.ENV_ID, **({"world": "room"} | kwargs))   # keeps the type


def test_config_as_a_preset_a_yaml_or_toml_file_or_a_dict(tmp_path):
    (tmp_path / "fast.yaml").write_text("sim:\n  time_limit_s: 7\n")
    (tmp_path / "fast.toml").write_text("[sim]\ntime_limit_s = 8\n")
    cases = {str(tmp_path / "fast.yaml"): 7.0, tmp_path / "fast.toml": 8.0,
             "default": Config().sim.time_limit_s, None: Config().sim.time_limit_s}
    for config, limit in cases.items():
        env = gymnasium.make(envs.ENV_ID, world="room", config=config)
        assert env.unwrapped.config.sim.time_limit_s == limit
    env = gymnasium.make(envs.ENV_ID, world="room", config={"sim": {"time_limit_s": 9}})
    assert env.unwrapped.config == Config().with_overrides(["sim.time_limit_s=9"])
    literal = gymnasium.make(envs.ENV_ID, world="room", config="thesis-literal")
    assert literal.unwrapped.config.grid.devote_on_miss is False
    (tmp_path / "bad.yaml").write_text("sim:\n  time_limit_s: fast\n")
    with pytest.raises(ValueError, match=r"bad.yaml.*sim.time_limit_s"):
        envs.SonarNavEnv("room", str(tmp_path / "bad.yaml"))


def test_world_as_a_name_a_path_or_a_world(tmp_path, tiny_world_yaml):
    (tmp_path / "tiny.yaml").write_text(tiny_world_yaml)
    for world in (tmp_path / "tiny.yaml", str(tmp_path / "tiny.yaml")):
        assert envs.SonarNavEnv(world).world.name == "tiny"
    room = load_world("room")
    assert envs.SonarNavEnv(room).world is room
    assert envs.SonarNavEnv().world.name == "fig3-1"


# ---------------------------------------------------------------- the image form


def test_image_observation_is_a_channel_first_image_of_the_window():
    env = gymnasium.make(envs.ENV_ID, world="room", config=FAST, observation="image")
    votes = gymnasium.make(envs.ENV_ID, world="room", config=FAST)
    space = env.observation_space["window"]
    # what image policies take: 3 axes, channels first, uint8 in [0, 255], >= 36 x 36
    assert (space.shape, space.dtype) == ((1, 66, 66), np.uint8)
    assert (space.low == 0).all() and (space.high == 255).all()
    c_max = Config().grid.c_max
    for other in ("ranges", "pan_angle", "goal", "speed"):
        assert env.observation_space[other] == votes.observation_space[other]
    rng = np.random.default_rng(4)
    image, _ = env.reset(seed=4)
    window, _ = votes.reset(seed=4)
    seen = set()
    for _ in range(15):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        image, *_ = env.step(action)
        window, *_ = votes.step(action)
        expected = np.floor(window["window"] * (255 / c_max) + 0.5).astype(np.uint8)
        np.testing.assert_array_equal(image["window"][0], np.kron(expected,
                                                                  np.ones((2, 2), np.uint8)))
        for key in ("ranges", "pan_angle", "goal", "speed"):
            np.testing.assert_array_equal(image[key], window[key])
        seen |= set(np.unique(window["window"]).tolist())
    assert len(seen) > 3 and image["window"] in space
    levels = env.unwrapped._image_levels
    assert (levels[0], levels[c_max]) == (0, 255) and (np.diff(levels) > 0).all()


@pytest.mark.parametrize("cells", [31, 37])
def test_image_is_at_least_36_pixels_for_any_window(cells):
    config = FAST.with_overrides([f"planner.window_cells={cells}"])
    env = envs.SonarNavEnv("room", config, observation="image")
    scale = 2 if cells < 36 else 1
    assert env.observation_space["window"].shape == (1, cells * scale, cells * scale)
    observation, _ = env.reset(seed=0)
    assert observation in env.observation_space


def test_image_observation_passes_check_env_with_warnings_as_errors():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(envs.ENV_ID, world="room", config=FAST, observation="image",
                             render_mode="rgb_array")
        check_env(env.unwrapped)
        env.close()
