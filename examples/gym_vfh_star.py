"""VFH* inside the Gymnasium environment, then a random agent for comparison.

    python examples/gym_vfh_star.py --world course-a --seed 3
    python examples/gym_vfh_star.py --observation image    # the window as a 1 x 66 x 66 image

``PlannerPolicy`` lets a registered planner answer every decision, so VFH* in the
environment flies exactly what ``sonarnav fly --world W --seed S`` flies; ``info``
carries each decision and the normalised action nearest to it (for imitation learning).
Needs ``pip install 'sonarnav[rl]'``.
"""

import argparse

import gymnasium
import numpy as np

import sonarnav.envs  # PlannerPolicy; `import sonarnav` alone registers sonarnav/SonarNav-v0
from sonarnav import Config


def episode(env, seed: int, policy) -> tuple[str, float, int]:
    """Run one episode with ``policy(observation) -> action``; outcome, return, steps."""
    observation, info = env.reset(seed=seed)
    total, steps, done = 0.0, 0, False
    while not done:
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        total += reward
        steps += 1
        done = terminated or truncated
    return info["outcome"], total, steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="fig3-1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=180.0, help="seconds")
    parser.add_argument("--observation", choices=sonarnav.envs.OBSERVATIONS, default="dict",
                        help="the active window as votes (dict) or a channel-first image")
    args = parser.parse_args()

    config = Config().with_overrides([f"sim.time_limit_s={args.time_limit}"])
    env = gymnasium.make(sonarnav.envs.ENV_ID, world=args.world, config=config,
                         observation=args.observation)
    print("observation space:", env.observation_space)
    print("action space:", env.action_space)

    vfh_star = sonarnav.envs.PlannerPolicy(env, "vfh-star")
    outcome, total, steps = episode(vfh_star, args.seed, lambda observation: None)
    print(f"VFH*: {outcome} after {steps} steps, return {total:.2f}")

    random_env = gymnasium.make(sonarnav.envs.ENV_ID, world=args.world, config=config,
                                observation=args.observation)
    rng = np.random.default_rng(args.seed)
    outcome, total, steps = episode(
        random_env, args.seed, lambda observation: rng.uniform(-1, 1, 2).astype(np.float32))
    print(f"random agent: {outcome} after {steps} steps, return {total:.2f}")


if __name__ == "__main__":
    main()
