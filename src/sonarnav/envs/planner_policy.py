"""``PlannerPolicy``: any registered planner as the policy of a ``SonarNavEnv``.

A planner decides from the whole ``Observation`` the simulator builds at a decision (the
full certainty grid, the state after that tick's sonar readings, the goal, the time), and
its command may lie outside the normalised action range (the trapped manoeuvre's 180°
turn is three times ω_max·T off the nose). So the wrapper does not squeeze the planner
through the action: it lets the planner answer the simulator's decisions itself
(``SonarNavEnv.drive_with``) and ``step`` ignores its action argument. The flight is then
exactly that of ``run_episode`` and ``sonarnav fly`` with the same world, start, goal,
parameters and seed — the same decisions at the same ticks, bit for bit. ``info``
carries the planner's ``decision`` and the normalised ``action`` nearest to its command
(``action_from_command``), e.g. for imitation learning.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from sonarnav.envs.sonarnav_env import SonarNavEnv, action_from_command
from sonarnav.planning import Planner, make_planner


class PlannerPolicy(gym.Wrapper):
    """Drive a ``SonarNavEnv`` (possibly wrapped) with ``planner``: a registered name
    (``sonarnav planners``) or a ``Planner``. ``step()`` takes no action (any given is
    ignored)."""

    def __init__(self, env: gym.Env, planner: str | Planner) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, SonarNavEnv):
            raise TypeError(f"PlannerPolicy drives a SonarNavEnv, got {type(base).__name__}")
        self.base = base
        self.planner = make_planner(planner, base.config) if isinstance(planner, str) \
            else planner
        base.drive_with(self.planner)
        self._idle = np.zeros(2, dtype=np.float32)      # in the action space; not read

    def step(self, action=None):
        yaw = self.base.sim.state.yaw
        observation, reward, terminated, truncated, info = self.env.step(self._idle)
        decision = self.base.decision
        if decision is not None:
            config = self.base.config
            info = info | {"decision": decision, "action": action_from_command(
                decision.command, yaw, config.vehicle, config.sim.planner_period_s)}
        return observation, reward, terminated, truncated, info
