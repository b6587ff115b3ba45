"""The simulation: the steppable ``Simulator``, its end conditions, recorders and the
behaviour measures computed from a recorded trace."""

from sonarnav.sim.simulator import OUTCOMES, Episode, EpisodeError, Trace, check_task, run_episode

__all__ = ["OUTCOMES", "Episode", "EpisodeError", "Trace", "check_task", "run_episode"]
