"""Gymnasium environments over the sonarnav simulator (optional extra ``sonarnav[rl]``).

Importing this package registers ``sonarnav/SonarNav-v0``::

    import gymnasium
    import sonarnav.envs  # registers the environment

    env = gymnasium.make("sonarnav/SonarNav-v0", world="course-a")

(or, without the import, ``gymnasium.make("sonarnav.envs:sonarnav/SonarNav-v0", …)``).
``PlannerPolicy(env, "vfh-star")`` runs a registered planner as the policy.
"""

from __future__ import annotations

try:  # optional extra
    import gymnasium
except ImportError:
    raise ImportError("sonarnav.envs needs the optional RL extra: pip install "
                      "'sonarnav[rl]'") from None

ENV_ID = "sonarnav/SonarNav-v0"


def register_envs() -> None:
    """Register ``ENV_ID`` with Gymnasium (once; importing this package does it)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="sonarnav.envs.sonarnav_env:SonarNavEnv")


register_envs()

from sonarnav.envs.planner_policy import PlannerPolicy  # noqa: E402
from sonarnav.envs.sonarnav_env import (  # noqa: E402
    SonarNavEnv,
    action_from_command,
    command_from_action,
)

__all__ = ["ENV_ID", "PlannerPolicy", "SonarNavEnv", "action_from_command",
           "command_from_action", "register_envs"]
