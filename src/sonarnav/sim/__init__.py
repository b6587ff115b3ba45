"""The simulation: the steppable ``Simulator``, its end conditions, recorders, the
``Episode`` it produces and behaviour measures computed from a recorded trace."""

from sonarnav.recording.base import DecisionRecord, Recorder
from sonarnav.sim.conditions import Collision, EndCondition, GoalReached, Progress, TimeLimit
from sonarnav.sim.episode import OUTCOMES, Episode, EpisodeStats, PoseError
from sonarnav.sim.recorders import Snapshot, Trace, TraceRecorder
from sonarnav.sim.simulator import EpisodeError, Simulator, check_task, run_episode

__all__ = ["OUTCOMES", "Collision", "DecisionRecord", "EndCondition", "Episode",
           "EpisodeError", "EpisodeStats", "GoalReached", "PoseError", "Progress", "Recorder",
           "Simulator", "Snapshot", "TimeLimit", "Trace", "TraceRecorder", "check_task",
           "run_episode"]
