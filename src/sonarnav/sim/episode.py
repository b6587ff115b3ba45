"""The result of one flight: ``Episode`` (statistics, final map, optional trace).

``EpisodeStats`` is the one home of an episode's statistics: the Monte Carlo rows, the
results store's columns and ``Episode.summary`` are all built from its fields.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from sonarnav.geometry import Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.sim.recorders import Trace

OUTCOMES = ("reached", "collision", "timeout", "trapped", "failsafe", "error")


@dataclass(frozen=True)
class EpisodeStats:
    """Outcome and statistics of one flight.

    ``outcome`` one of ``OUTCOMES``; ``time_s`` flight time (s); ``path_length_m``
    distance flown (m); ``steps`` planner decisions; ``min_clearance_m`` least distance
    from the vehicle's disc to an obstacle (m); ``decision_time_mean_s`` and
    ``decision_time_p95_s`` wall time of a decision (s); ``searches`` decisions that ran
    a look-ahead search; ``trapped_count`` decisions that found no free direction;
    ``recoveries`` recovery behaviours begun (the vehicle had stalled:
    ``planning.recovery``).
    """

    outcome: str
    time_s: float
    path_length_m: float
    steps: int
    min_clearance_m: float
    decision_time_mean_s: float
    decision_time_p95_s: float
    searches: int
    trapped_count: int
    # the on-board estimate against the truth (``PoseError``; 0 with the known pose)
    ate_rmse_m: float = 0.0
    pose_error_final_m: float = 0.0
    pose_error_max_m: float = 0.0
    recoveries: int = 0

    @property
    def reached(self) -> bool:
        return self.outcome == "reached"

    @property
    def collided(self) -> bool:
        return self.outcome == "collision"

    def row(self) -> dict[str, Any]:
        """Every statistic plus ``reached`` and ``collided`` (0/1), unrounded."""
        return {**dataclasses.asdict(self), "reached": int(self.reached),
                "collided": int(self.collided)}


STAT_FIELDS = tuple(f.name for f in dataclasses.fields(EpisodeStats))
TIMING_FIELDS = ("decision_time_mean_s", "decision_time_p95_s")


@dataclass(frozen=True)
class PoseError:
    """How far the on-board estimate was from the true position over a flight (m),
    sampled every physics tick: the root mean square (the absolute trajectory error,
    ``ate_rmse_m``), at the end (``final_m``) and the largest (``max_m``). All 0 with
    ``localization.method = truth``."""

    ate_rmse_m: float = 0.0
    final_m: float = 0.0
    max_m: float = 0.0

    def summary(self) -> dict[str, float]:
        """The three, rounded to 1 mm."""
        return {k: round(v, 3) for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True)
class Episode:
    """One flight: its ``stats``, the final certainty ``grid``, the ``pose_error`` of the
    on-board estimate, when recorded, the ``trace``, and the vehicle's true ``final``
    pose (for evaluation: the simulator's truth). The statistics are also readable as
    attributes (``episode.outcome``)."""

    stats: EpisodeStats
    grid: CertaintyGrid
    trace: Trace | None = None
    final: Pose | None = None

    @property
    def pose_error(self) -> PoseError:
        """The on-board estimate's error over the flight (from ``stats``)."""
        s = self.stats
        return PoseError(s.ate_rmse_m, s.pose_error_final_m, s.pose_error_max_m)

    def __getattr__(self, name: str) -> Any:
        if name in STAT_FIELDS or name in ("reached", "collided"):
            return getattr(self.stats, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def summary(self) -> dict[str, Any]:
        """JSON-friendly statistics (no arrays); lengths and times rounded to 1 mm / 1 ms
        except the decision timings."""
        row = self.stats.row()
        for key in ("time_s", "path_length_m", "min_clearance_m"):
            row[key] = round(row[key], 3)
        row["reached"], row["collided"] = self.reached, self.collided
        return {key: row[key] for key in ("outcome", "reached", "collided", *STAT_FIELDS[1:])}
