"""The Gymnasium environment: the conformance checker with warnings as errors, spaces,
actions, rewards and episode ends, seeding, rendering, and planners inside it flying
exactly what `run_episode` and `sonarnav fly` fly."""

import json
import math
import warnings

import numpy as np
import pytest

from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.cli import main
from sonarnav.evaluation.experiment import episode_seed
from sonarnav.evaluation.tasks import sample_tasks
from sonarnav.geometry import Pose

gymnasium = pytest.importorskip("gymnasium")
envs = pytest.importorskip("sonarnav.envs")
from gymnasium.utils.env_checker import check_env  # noqa: E402

FAST = Config().with_overrides(["sim.time_limit_s=20"])


@pytest.mark.parametrize("world", ["room", "tiny"])
def test_check_env_passes_with_warnings_as_errors(world, tmp_path, tiny_world_yaml):
    if world == "tiny":        # a world with no start or goal of its own: random tasks
        (tmp_path / "tiny.yaml").write_text(tiny_world_yaml)
        world = str(tmp_path / "tiny.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gymnasium.make(envs.ENV_ID, world=world, config=FAST, render_mode="rgb_array")
        check_env(env.unwrapped)
        env.close()


@pytest.mark.parametrize("env_id", ["sonarnav/SonarNav-v0", "sonarnav:sonarnav/SonarNav-v0",
                                    "sonarnav.envs:sonarnav/SonarNav-v0"])
def test_make_by_module_and_id(env_id):
    env = gymnasium.make(env_id, world="room")
    assert isinstance(env.unwrapped, envs.SonarNavEnv)
    assert env.unwrapped.world.name == "room"


def _fly_env(env, seed, start=None, goal=None):
    """Step ``env`` (a PlannerPolicy) to the end; the vehicle position after each step."""
    options = {} if start is None else {"start": start, "goal": goal}
    env.reset(seed=seed, options=options)
    sim = env.unwrapped.sim
    positions, done, info = [], False, {}
    while not done:
        _, _, terminated, truncated, info = env.step()
        positions.append((sim.state.x, sim.state.y))
        done = terminated or truncated
    return positions, info, terminated, truncated


def _tasks():
    """Built-in tasks and random course tasks with Monte Carlo seeds, flown by VFH*
    (close quarters: with stop-and-turn manoeuvres, whose 180° heading no normalised
    action could carry), by VFH (circling in front of the long wall), by
    ``vfh-star-global`` (its own, finer map) and by an OMPL planner (its process-wide
    seed reseeded per plan)."""
    config = Config()
    tasks = [("vfh-star", "fig3-1", None, None, 0), ("vfh-star", "close-quarters", None, None, 0),
             ("vfh", "long-wall", None, None, 0), ("vfh-star-global", "fig3-1", None, None, 0),
             ("rrt-connect", "fig3-1", None, None, 0)]
    for task in sample_tasks(load_world("course-b"), 2, np.random.default_rng(7), config):
        tasks.append(("vfh-star", "course-b", task.start, task.goal,
                      episode_seed(7, task.task_id, 0)))
    return tasks


@pytest.mark.parametrize(("planner", "world_name", "start", "goal", "seed"), _tasks())
def test_a_planner_in_the_env_flies_exactly_what_run_episode_flies(planner, world_name, start,
                                                                   goal, seed):
    config = Config().with_overrides(["sim.time_limit_s=60"])
    world = load_world(world_name)
    episode = run_episode(world, make_planner(planner, config), config,
                          np.random.default_rng(seed), start=start, goal=goal)
    env = envs.PlannerPolicy(gymnasium.make(envs.ENV_ID, world=world, config=config), planner)
    positions, info, terminated, truncated = _fly_env(env, seed, start, goal)
    trace, every = episode.trace, env.unwrapped.sim.plan_every
    expected = [(trace.x[min(i * every, len(trace.x) - 1)],
                 trace.y[min(i * every, len(trace.x) - 1)])
                for i in range(1, len(positions) + 1)]
    assert positions == expected                          # the same path, bit for bit
    assert info["outcome"] == episode.outcome and info["t_s"] == episode.time_s
    assert terminated == (episode.outcome in ("reached", "collision"))
    assert truncated == (episode.outcome in ("timeout", "trapped"))
    assert isinstance(info["decision"].command.heading, float)


def test_trapped_flight_is_covered_by_the_equivalence_cases():
    config = Config().with_overrides(["sim.time_limit_s=60"])
    episode = run_episode(load_world("close-quarters"), make_planner("vfh-star", config),
                          config, np.random.default_rng(0), record=False)
    assert episode.trapped_count > 0


def test_vfh_star_in_the_env_matches_sonarnav_fly(tmp_path, capsys):
    assert main(["fly", "--world", "room", "--seed", "5", "--json", "--out",
                 str(tmp_path)]) == 0
    flown = json.loads(capsys.readouterr().out)
    env = envs.PlannerPolicy(gymnasium.make(envs.ENV_ID, world="room"), "vfh-star")
    positions, info, _, _ = _fly_env(env, 5)
    sim = env.unwrapped.sim
    assert info["outcome"] == flown["outcome"]
    assert round(info["t_s"], 3) == flown["time_s"]
    assert round(sim.path_length_m, 3) == flown["path_length_m"]
    assert len(positions) == flown["steps"]


def test_actions_map_onto_commands_and_back():
    vehicle, period = Config().vehicle, 0.2
    full_left = envs.command_from_action([1.0, 1.0], 0.3, vehicle, period)
    assert full_left.heading == pytest.approx(0.3 + vehicle.max_yaw_rate * period)
    assert full_left.speed == vehicle.max_speed_mps
    hover = envs.command_from_action([0.0, -1.0], 0.3, vehicle, period)
    assert (hover.heading, hover.speed) == (pytest.approx(0.3), 0.0)
    assert envs.command_from_action([5.0, 9.0], 0.0, vehicle, period) == \
        envs.command_from_action([1.0, 1.0], 0.0, vehicle, period)
    action = np.array([-0.4, 0.25], dtype=np.float32)
    back = envs.action_from_command(envs.command_from_action(action, 2.9, vehicle, period),
                                    2.9, vehicle, period)
    np.testing.assert_allclose(back, action, atol=1e-6)


def test_agent_actions_steer_the_vehicle():
    env = gymnasium.make(envs.ENV_ID, world="room", config=FAST)
    obs, _ = env.reset(seed=0)
    yaw0 = env.unwrapped.sim.state.yaw
    for _ in range(5):                                    # turn left in place for 1 s
        obs, *_ = env.step(np.array([1.0, -1.0], dtype=np.float32))
    state = env.unwrapped.sim.state
    assert math.degrees(state.yaw - yaw0) == pytest.approx(60.0 - 10.0, abs=12.0)
    assert obs["speed"][0] == 0.0
    x, y = state.x, state.y
    for _ in range(10):                                   # straight ahead at full speed
        obs, *_ = env.step(np.array([0.0, 1.0], dtype=np.float32))
    moved = math.hypot(env.unwrapped.sim.state.x - x, env.unwrapped.sim.state.y - y)
    assert 1.0 < moved <= 2.0 * Config().vehicle.max_speed_mps
    assert obs["speed"][0] > 1.0


def test_observation_is_what_the_vehicle_knows():
    env = gymnasium.make(envs.ENV_ID, world="room")
    env.reset(seed=1, options={"start": (3.0, 3.0, math.pi / 2), "goal": (3.0, 8.0)})
    obs, *_ = env.step(np.zeros(2, dtype=np.float32))
    sim = env.unwrapped.sim
    state = sim.state
    np.testing.assert_array_equal(obs["window"], sim.grid.window(state.x, state.y, 33))
    dx, dy = 3.0 - state.x, 8.0 - state.y
    expected_goal = [math.cos(state.yaw) * dx + math.sin(state.yaw) * dy,
                     -math.sin(state.yaw) * dx + math.cos(state.yaw) * dy]
    np.testing.assert_allclose(obs["goal"], expected_goal, rtol=1e-5)
    assert obs["goal"][0] > 4.0 and abs(obs["goal"][1]) < 0.5    # the goal is ahead
    readings = env.unwrapped._latest.readings
    pan = readings["pan"]
    assert obs["pan_angle"][0] == pytest.approx(sim.sonars.pan_angle(pan.t_s), abs=1e-6)
    forward = readings["forward"].range_m
    assert obs["ranges"][0] == pytest.approx(forward if math.isfinite(forward)
                                             else Config().sonar.max_range_m)


def test_rewards_and_episode_ends():
    env = envs.PlannerPolicy(gymnasium.make(envs.ENV_ID, world="room", success_bonus=7.0),
                             "vfh-star")
    _, info = env.reset(seed=0)
    start_distance, total, done = info["goal_distance_m"], 0.0, False
    while not done:
        _, reward, terminated, truncated, info = env.step()
        total += reward
        done = terminated or truncated
    assert info["outcome"] == "reached" and terminated and not truncated
    assert total == pytest.approx(start_distance - info["goal_distance_m"] + 7.0)
    short = gymnasium.make(envs.ENV_ID, world="room",
                           config=Config().with_overrides(["sim.time_limit_s=1"]))
    short.reset(seed=0)
    ends = [short.step(np.array([0.0, -1.0], dtype=np.float32))[2:4] for _ in range(5)]
    assert ends[-1] == (False, True) and ends[:-1] == [(False, False)] * 4


def test_collision_is_penalised_and_terminates():
    env = gymnasium.make(envs.ENV_ID, world="room", collision_penalty=3.0)
    env.reset(seed=0, options={"start": Pose(1.0, 6.0, math.pi), "goal": (12.0, 6.0)})
    done, reward, info = False, 0.0, {}
    while not done:
        _, reward, terminated, truncated, info = env.step(np.array([0.0, 1.0], np.float32))
        done = terminated or truncated
    assert info["outcome"] == "collision" and terminated
    assert reward < -3.0 + 0.5


def test_same_seed_same_episode_and_rendering():
    env = gymnasium.make(envs.ENV_ID, world="fig3-1", render_mode="rgb_array")
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=11)
        rng = np.random.default_rng(0)
        for _ in range(10):
            obs, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        runs.append(obs)
    for key in runs[0]:
        np.testing.assert_array_equal(runs[0][key], runs[1][key])
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10


def test_bad_arguments():
    with pytest.raises(ValueError, match="render_mode"):
        envs.SonarNavEnv("room", render_mode="human")
    env = envs.SonarNavEnv("room")
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options={"strat": (1, 1, 0)})
    with pytest.raises(TypeError, match="drives a SonarNavEnv"):
        envs.PlannerPolicy(gymnasium.make("CartPole-v1"), "vfh-star")
