"""``SonarNavEnv``: a Gymnasium shell over the steppable ``sim.Simulator``.

The simulator knows nothing of reinforcement learning: the environment gives it a
planner of its own (``_Pilot``) that answers each decision with the command the agent
chose, and reads what the vehicle sensed through a recorder (``_Latest``). One
environment step is one planner period (``sim.planner_period_s``, 0.2 s = 20 physics
ticks by default): the command holds while the simulator senses, maps and moves.
"""

from __future__ import annotations

import difflib
import math
import numbers
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sonarnav import detmath
from sonarnav.config import PRESETS, Config, GridConfig, VehicleConfig
from sonarnav.evaluation.tasks import sample_tasks
from sonarnav.geometry import Pose, angle_diff, wrap_angle
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning.base import Decision, Observation, Planner
from sonarnav.recording import DecisionRecord
from sonarnav.sensing.sonar import Beam
from sonarnav.sim.simulator import Simulator
from sonarnav.types import Belief, Command, Reading, VehicleState
from sonarnav.world import World, load_world

TERMINAL = ("reached", "collision")       # outcomes that end the MDP: terminated
CUT_OFF = ("timeout", "trapped")          # outcomes that cut the episode short: truncated
OBSERVATIONS = ("dict", "image")          # the observation forms (the ``observation`` argument)
MIN_IMAGE_PX = 36   # the smallest image the NatureCNN of stable-baselines3's CnnPolicy takes
ACCEPTED_ACTION = ("a sequence or array of 2 finite numbers [turn, speed] (the action space "
                   "Box(-1, 1, (2,), float32); values beyond [-1, 1] are clipped)")


def checked_action(action) -> np.ndarray:
    """``action`` as a float64 ``[turn, speed]``, or a ``ValueError`` saying what an action
    is: 2 finite real numbers (NaN, inf, another shape, or anything not a number is
    refused; values beyond [−1, 1] are kept, ``command_from_action`` clips them)."""
    try:
        raw = np.asarray(action)
    except ValueError:                               # ragged, e.g. [1.0, [2.0, 3.0]]
        raw = np.asarray(action, dtype=object)
    if raw.dtype.kind not in "iuf" or raw.shape != (2,):
        kind = f"shape {raw.shape}" if raw.dtype.kind in "iuf" else f"dtype {raw.dtype}"
        raise ValueError(f"action must be {ACCEPTED_ACTION}, got {_short(action)} ({kind})")
    values = raw.astype(np.float64)
    if not np.isfinite(values).all():
        raise ValueError(f"action must be {ACCEPTED_ACTION}, got {_short(action)} "
                         "(not finite)")
    return values


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else f"{text[:77]}..."


def command_from_action(action, yaw: float, vehicle: VehicleConfig,
                        period_s: float) -> Command:
    """The ``Command`` of a normalised action ``[turn, speed]`` (each clipped to [−1, 1]).

    ``turn`` is the heading rate as a fraction of ω_max: the commanded heading is
    yaw + turn·ω_max·T for the decision period T (s); ``speed`` maps [−1, 1] onto
    [0, v_max] (m/s). A non-finite or wrongly shaped action is a ``ValueError``
    (``checked_action``).
    """
    turn, speed = np.clip(checked_action(action), -1.0, 1.0)
    return Command(heading=wrap_angle(yaw + turn * vehicle.max_yaw_rate * period_s),
                   speed=0.5 * (speed + 1.0) * vehicle.max_speed_mps)


def action_from_command(command: Command, yaw: float, vehicle: VehicleConfig,
                        period_s: float) -> np.ndarray:
    """The normalised action nearest to ``command`` (float32 ``[turn, speed]``), the
    inverse of ``command_from_action`` where the command lies in its range. A planner's
    heading more than ω_max·T off the nose (e.g. the 180° trapped turn) is clipped: this
    is why ``PlannerPolicy`` hands the planner's command to the simulator directly."""
    turn = angle_diff(command.heading, yaw) / (vehicle.max_yaw_rate * period_s)
    speed = 2.0 * command.speed / vehicle.max_speed_mps - 1.0
    return np.clip(np.array([turn, speed], dtype=np.float32), -1.0, 1.0)


class _Pilot:
    """The planner the simulator asks: the agent's command, or a driving planner's."""

    name = "gymnasium"

    def __init__(self) -> None:
        self.command = Command(heading=0.0, speed=0.0)
        self.driver: Planner | None = None
        self.decision: Decision | None = None

    @property
    def grid_config(self) -> GridConfig | None:
        """The driving planner's own map (``planning.base.map_config``), if it names one:
        ``vfh-star-global`` and the sampling planners map on finer cells."""
        return getattr(self.driver, "grid_config", None)

    def reset(self, rng: np.random.Generator) -> None:
        self.decision = None
        if self.driver is not None:
            self.driver.reset(rng)

    def decide(self, observation: Observation) -> Decision:
        if self.driver is not None:
            self.decision = self.driver.decide(observation)
        else:
            self.decision = Decision(command=self.command, direction=self.command.heading)
        return self.decision


class _Latest:
    """A recorder that keeps the latest reading of each sonar and the path (m)."""

    def __init__(self) -> None:
        self.readings: dict[str, Reading] = {}
        self.path: list[tuple[float, float]] = []

    def on_tick(self, tick: int, t_s: float, state: VehicleState, belief: Belief,
                grid: CertaintyGrid) -> None:
        self.path.append((state.x, state.y))

    def on_reading(self, reading: Reading) -> None:
        self.readings[reading.sonar] = reading

    def on_decision(self, record: DecisionRecord) -> None:
        """Decisions are the pilot's own."""

    def close(self, outcome: str) -> None:
        """Nothing to finish."""


def _world_argument(world) -> World:
    if isinstance(world, World):
        return world
    if isinstance(world, str | os.PathLike):
        return load_world(Path(world) if isinstance(world, os.PathLike) else world)
    raise TypeError(f"world must be a built-in world name (see `sonarnav worlds`), a path "
                    f"to a map file (ROS map or shape-world YAML, ASCII .txt) or a World, "
                    f"got {type(world).__name__} {_short(world)}")


ACCEPTED_CONFIG = (f"a Config, a preset name ({', '.join(PRESETS)}), a path to a YAML or TOML "
                   "config file, a dict of groups ({'sim': {'time_limit_s': 20}}) or None")


def _config_argument(config) -> Config:
    if config is None:
        return Config()
    if isinstance(config, Config):
        return config
    if isinstance(config, str) and config in PRESETS:
        return PRESETS[config]
    if isinstance(config, str | os.PathLike):
        path = Path(config)
        if not path.is_file():
            close = difflib.get_close_matches(str(config), PRESETS, n=1)
            hint = f"; did you mean the preset {close[0]!r}?" if close else ""
            raise ValueError(f"config {str(config)!r} is neither a preset nor a config "
                             f"file{hint} (accepted: {ACCEPTED_CONFIG})")
        return Config.load(path)      # a ConfigError (a ValueError) names the file and key
    if isinstance(config, Mapping):
        try:
            return Config.from_dict(dict(config))
        except ValueError as exc:                       # ConfigError: the group and key
            raise type(exc)(f"config: {exc}") from None
    raise TypeError(f"config must be {ACCEPTED_CONFIG}, got {type(config).__name__} "
                    f"{_short(config)}")


def _weight_argument(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a finite number >= 0, got {type(value).__name__} "
                        f"{_short(value)}")
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def _choice_argument(name: str, value, accepted: tuple[str, ...], none_ok: bool) -> None:
    if (value is None and none_ok) or (isinstance(value, str) and value in accepted):
        return
    close = difflib.get_close_matches(value, accepted, n=1) if isinstance(value, str) else []
    hint = f"; did you mean {close[0]!r}?" if close else ""
    choices = ", ".join(repr(choice) for choice in (*((None,) if none_ok else ()), *accepted))
    raise ValueError(f"{name} must be one of {choices}, got {_short(value)}{hint}")


class SonarNavEnv(gym.Env):
    """## Description

    A quadrotor at constant altitude flies to a goal through a world it knows only from
    its sonars: a forward one and one panning ±90°, which build a certainty grid by
    voting (thesis ch. 3). The agent steers it at the planner rate (5 Hz by default);
    sensing, mapping, vehicle dynamics and end conditions are those of ``sonarnav fly``.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: ``[turn, speed]``. ``turn`` is the heading rate as a
    fraction of ω_max (60 °/s): the commanded heading is yaw + turn·ω_max·T for the
    step's duration T; ``speed`` maps onto [0, v_max] (1.524 m/s). The vehicle follows
    with its yaw-acceleration and acceleration limits (``command_from_action``). Values
    beyond [−1, 1] are clipped; an action that is not 2 finite numbers (NaN, inf, another
    shape) is refused with a ``ValueError`` before the simulator is touched, so the
    episode goes on with the next valid action.

    ## Observation Space

    A ``Dict``:

    * ``ranges`` — ``Box(0, max_range, (2,), float32)``: the latest forward and panning
      sonar ranges (m); a reading with no return reads the maximum range (6.096 m).
    * ``pan_angle`` — ``Box(-pan_limit, pan_limit, (1,), float32)``: the panning sonar's
      angle at its latest reading (rad, left of the nose positive).
    * ``window`` — the active window of the certainty grid centred on the vehicle
      (``[j, i]`` rows northwards, columns eastwards, the vehicle at the centre; 33 × 33
      cells of 0.15 m by default), in one of two forms (the ``observation`` argument):

      * ``"dict"`` (default): ``Box(0, c_max, (w_s, w_s), uint8)``, the votes.
      * ``"image"``: ``Box(0, 255, (1, k·w_s, k·w_s), uint8)``, a channel-first image:
        the votes scaled to 0–255 (255·votes / c_max, rounded half up), each cell a
        k × k block of pixels, k the smallest whole number making the image at least
        36 pixels wide (k = 2: 66 × 66 by default), the smallest input of the NatureCNN
        of stable-baselines3's ``CnnPolicy``; its ``MultiInputPolicy`` takes the whole
        ``Dict`` (a CNN on the image, an MLP on the vectors) with no warning.
    * ``goal`` — ``Box(-d, d, (2,), float32)``: the goal in ``base_link`` (x forward,
      y left, m); d is the diagonal of the world.
    * ``speed`` — ``Box(0, v_max, (1,), float32)``: forward speed (m/s).

    ## Rewards

    Per step: ``progress_weight`` × the distance gained towards the goal (m);
    ``− collision_penalty`` on a collision; ``+ success_bonus`` on reaching the goal.

    ## Starting State

    Hovering at the start pose: the world's own start and goal, those of
    ``reset(options={"start": (x, y, yaw), "goal": (x, y)})`` (m, m, rad), or — for a
    world with none — a random task drawn with the environment's generator.

    ## Episode End

    ``terminated`` when the goal is reached (within ``sim.goal_tolerance_m``) or the
    vehicle collides; ``truncated`` at the time limit (``sim.time_limit_s``) or when it
    has made no progress for ``sim.trapped_time_s`` ("trapped"). ``info["outcome"]``
    names the end (None before it).

    ## Arguments

    ``gymnasium.make("sonarnav/SonarNav-v0", **arguments)`` (the id is registered by
    ``import sonarnav``) or ``SonarNavEnv(**arguments)``; strings, numbers and dicts are
    enough for every argument, so they can come from a training framework's YAML.

    * ``world`` — a built-in world name (``sonarnav worlds``; an unknown name is a
      ``ValueError`` with a "did you mean"), a path (``str`` or ``Path``) to a map file
      (ROS map or shape-world YAML, ASCII ``.txt``: what ``load_world`` accepts) or a
      ``World``. Default ``"fig3-1"``.
    * ``config`` — a ``Config``, a preset name (``"default"``, ``"thesis-literal"``), a
      path to a YAML or TOML config file (groups of keys, any subset, over the defaults,
      as ``sonarnav fly --config`` reads it), a dict of groups (``{"sim":
      {"time_limit_s": 20}}``, as ``Config.from_dict`` takes) or None (``Config()``).
    * ``render_mode`` — None or ``"rgb_array"`` (the truth with path, beams, vehicle and
      goal beside the certainty map).
    * ``observation`` — ``"dict"`` (default) or ``"image"``: the form of ``window``.
    * ``progress_weight`` (per m), ``collision_penalty``, ``success_bonus`` — the reward,
      each a finite number ≥ 0 (defaults 1, 10, 10).

    A wrong type is a ``TypeError`` and a wrong value a ``ValueError``, each naming the
    argument and what it accepts.

    Seeding: ``reset(seed=n)`` seeds the generator that is the simulator's only source
    of randomness, so with the same start and goal ``reset(seed=n)`` flies what
    ``run_episode(…, numpy.random.default_rng(n))`` and ``sonarnav fly --seed n`` fly.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}  # noqa: RUF012 (gymnasium.Env declares it)

    def __init__(self, world: str | os.PathLike | World = "fig3-1",
                 config: Config | str | os.PathLike | Mapping | None = None, *,
                 render_mode: str | None = None, observation: str = "dict",
                 progress_weight: float = 1.0, collision_penalty: float = 10.0,
                 success_bonus: float = 10.0) -> None:
        _choice_argument("render_mode", render_mode, tuple(self.metadata["render_modes"]),
                         none_ok=True)
        _choice_argument("observation", observation, OBSERVATIONS, none_ok=False)
        self.progress_weight = _weight_argument("progress_weight", progress_weight)
        self.collision_penalty = _weight_argument("collision_penalty", collision_penalty)
        self.success_bonus = _weight_argument("success_bonus", success_bonus)
        self.world = _world_argument(world)
        self.config = _config_argument(config)
        self.render_mode = render_mode
        self.observation = observation
        self._pilot = _Pilot()
        self._latest = _Latest()
        self.sim = Simulator(self.world, self._pilot, self.config, recorders=[self._latest])
        self.beam = Beam.from_config(self.config.sonar)
        sonar, vehicle = self.config.sonar, self.config.vehicle
        size, c_max = self.config.planner.window_cells, self.config.grid.c_max
        reach = float(detmath.hypot(*self.world.size_m))
        pan = math.radians(sonar.pan_limit_deg)
        if observation == "image":
            self._image_scale = -(-MIN_IMAGE_PX // size)           # whole pixels per cell
            pixels = size * self._image_scale
            window = spaces.Box(0, 255, (1, pixels, pixels), np.uint8)
            # votes -> 0..255, rounded in whole numbers (the same bits on every machine)
            self._image_levels = ((np.arange(c_max + 1) * 255 + c_max // 2)
                                  // c_max).astype(np.uint8)
        else:
            window = spaces.Box(0, c_max, (size, size), np.uint8)
        self.observation_space = spaces.Dict({
            "ranges": spaces.Box(0.0, sonar.max_range_m, (2,), np.float32),
            "pan_angle": spaces.Box(-pan, pan, (1,), np.float32),
            "window": window,
            "goal": spaces.Box(-reach, reach, (2,), np.float32),
            "speed": spaces.Box(0.0, vehicle.max_speed_mps, (1,), np.float32),
        })
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._reach = reach
        self._distance = 0.0

    # ------------------------------------------------------------------ driving

    def drive_with(self, planner: Planner | None) -> None:
        """Let ``planner`` answer every decision (actions are then ignored), or give
        control back to the actions with None. Takes effect at the next ``reset``."""
        self._pilot.driver = planner

    @property
    def decision(self) -> Decision | None:
        """The latest decision (the agent's command, or the driving planner's)."""
        return self._pilot.decision

    # ------------------------------------------------------------------ Gymnasium API

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        start, goal = options.pop("start", None), options.pop("goal", None)
        if options:
            raise ValueError(f"unknown reset option(s) {', '.join(sorted(options))}; "
                             "accepted: start (x, y, yaw), goal (x, y)")
        if start is not None and not isinstance(start, Pose):
            start = Pose(*start)
        if (start or self.world.start) is None or (goal or self.world.goal) is None:
            task = sample_tasks(self.world, 1, self.np_random, self.config)[0]
            start, goal = start or task.start, goal or task.goal
        self._latest.readings.clear()
        self._latest.path.clear()
        self.sim.reset(self.np_random, start, goal)
        self._distance = self._goal_distance()
        return self._observation(), self._info()

    def step(self, action):
        # an action that is not 2 finite numbers raises here, before the simulator moves
        if self._pilot.driver is None:
            self._pilot.command = command_from_action(
                action, self.sim.state.yaw, self.config.vehicle,
                self.config.sim.planner_period_s)
        outcome = None
        while outcome is None:
            outcome = self.sim.step()
            if self.sim.tick % self.sim.plan_every == 0:
                break
        distance = self._goal_distance()
        reward = self.progress_weight * (self._distance - distance)
        self._distance = distance
        if outcome == "collision":
            reward -= self.collision_penalty
        elif outcome == "reached":
            reward += self.success_bonus
        return (self._observation(), float(reward), outcome in TERMINAL, outcome in CUT_OFF,
                self._info())

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        # lazy: matplotlib only when frames are rendered
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from sonarnav.plotting.flight import (
            draw_beams,
            draw_certainty,
            draw_goal,
            draw_vehicle,
            draw_world,
        )

        fig = Figure(figsize=(8.0, 4.0), dpi=80, layout="constrained")
        truth, certainty = fig.subplots(1, 2)
        draw_world(truth, self.world)
        path = np.array(self._latest.path, dtype=float).reshape(-1, 2)
        truth.plot(path[:, 0], path[:, 1], color="tab:red", lw=1.2)
        draw_beams(truth, list(self._latest.readings.values()), self.beam)
        draw_goal(truth, self.sim.goal, self.config.sim.goal_tolerance_m)
        draw_vehicle(truth, self.sim.state.pose, self.config.vehicle.radius_m)
        grid = self.sim.grid
        draw_certainty(certainty, grid.counts, grid.geometry, grid.config,
                       title=f"certainty map at {self.sim.t_s:.1f} s")
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    # ------------------------------------------------------------------ helpers

    def _goal_distance(self) -> float:
        return self.sim.state.pose.distance_to(self.sim.goal)

    def _observation(self) -> dict[str, np.ndarray]:
        # what the vehicle knows: its estimated state (the true one only with
        # localization.method = truth) and its own map
        state, sonar = self.sim.autopilot.state, self.config.sonar
        ranges = [self._latest.readings.get(name) for name in ("forward", "pan")]
        pan = ranges[1]
        dx, dy = self.sim.goal[0] - state.x, self.sim.goal[1] - state.y
        c, s = detmath.cos(state.yaw), detmath.sin(state.yaw)
        window = self.sim.grid.window(state.x, state.y, self.config.planner.window_cells)
        if self.observation == "image":
            k = self._image_scale
            window = self._image_levels[window].repeat(k, axis=0).repeat(k, axis=1)[None]
        return {
            "ranges": np.array([r.range_m if r is not None and math.isfinite(r.range_m)
                                else sonar.max_range_m for r in ranges], dtype=np.float32),
            "pan_angle": np.array([self.sim.sonars.pan_angle(pan.t_s if pan else 0.0)],
                                  dtype=np.float32),
            "window": window.astype(np.uint8),
            "goal": np.clip(np.array([c * dx + s * dy, -s * dx + c * dy], dtype=np.float32),
                            -self._reach, self._reach),
            "speed": np.clip(np.array([state.speed], dtype=np.float32), 0.0,
                             self.config.vehicle.max_speed_mps),
        }

    def _info(self) -> dict[str, Any]:
        decision = self._pilot.decision
        command = None if decision is None else decision.command
        return {"outcome": self.sim.outcome, "t_s": self.sim.t_s,
                "goal_distance_m": self._distance,
                "command": None if command is None else (command.heading, command.speed)}
