"""``sim``: the multi-rate simulation loop and its end conditions."""

from __future__ import annotations

from dataclasses import dataclass

from sonarnav.config.schema import check_ranges, param, register_group, require

MAX_TICKS_PER_EPISODE = 1_000_000   # sim.time_limit_s / sim.physics_dt_s at most


@register_group("sim")
@dataclass(frozen=True)
class SimConfig:
    """The multi-rate simulation loop and its end conditions."""

    physics_dt_s: float = param(0.01, "s", "kinematics and collision step", 1e-4, 0.1)
    planner_period_s: float = param(0.2, "s", "time between decisions: 5 Hz, the thesis's "
                                    "on-board target (§5.3)", 1e-4, 10)
    goal_tolerance_m: float = param(0.3, "m", "distance to the goal that counts as reached "
                                    "(thesis silent)", 0, 10, open_lo=True)
    time_limit_s: float = param(180.0, "s", "episode time limit (thesis silent)", 0, 36000,
                                open_lo=True)
    trapped_time_s: float = param(60.0, "s", "no progress for this long ends the episode",
                                  0, 36000, open_lo=True)
    progress_m: float = param(0.5, "m", "progress = getting this much closer to the goal",
                              0, 100, open_lo=True)
    snapshot_interval_s: float = param(1.0, "s", "certainty-map snapshots in the Trace",
                                       0.01, 36000)

    def __post_init__(self) -> None:
        check_ranges(self)
        require(self.planner_period_s >= self.physics_dt_s,
                "sim.planner_period_s must be >= sim.physics_dt_s")
        require(self.time_limit_s / self.physics_dt_s <= MAX_TICKS_PER_EPISODE,
                f"sim.time_limit_s / sim.physics_dt_s must be <= {MAX_TICKS_PER_EPISODE:,} "
                f"ticks per episode, got {self.time_limit_s!r} / {self.physics_dt_s!r}")
