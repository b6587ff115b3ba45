"""Gymnasium environments over the sonarnav simulator (optional extra ``sonarnav[rl]``).

``import sonarnav`` registers ``sonarnav/SonarNav-v0``, whether gymnasium is imported
before or after it, and imports neither gymnasium nor the environment for it::

    import gymnasium
    import sonarnav  # registers the environment

    env = gymnasium.make("sonarnav/SonarNav-v0", world="course-a")

With only gymnasium imported, ``gymnasium.make("sonarnav:sonarnav/SonarNav-v0", …)``
imports sonarnav first (Gymnasium ≥ 1.0 imports nothing for a namespace it does not
know). ``PlannerPolicy(env, "vfh-star")`` runs a registered planner as the policy.
"""

from __future__ import annotations

try:  # optional extra
    import gymnasium
except ImportError:
    raise ImportError("sonarnav.envs needs the optional RL extra: pip install "
                      "'sonarnav[rl]'") from None

import sonarnav

ENV_ID = sonarnav._GYMNASIUM_ENV_ID


def register_envs() -> None:
    """Register ``ENV_ID`` with Gymnasium (once; ``import sonarnav`` does it)."""
    sonarnav._register_gymnasium_env(gymnasium)


register_envs()

from sonarnav.envs.planner_policy import PlannerPolicy  # noqa: E402
from sonarnav.envs.sonarnav_env import (  # noqa: E402
    OBSERVATIONS,
    SonarNavEnv,
    action_from_command,
    checked_action,
    command_from_action,
)

__all__ = ["ENV_ID", "OBSERVATIONS", "PlannerPolicy", "SonarNavEnv", "action_from_command",
           "checked_action", "command_from_action", "register_envs"]
