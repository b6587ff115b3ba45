"""``faults``: sensor faults injected into the simulation and the on-board monitor that
detects them."""

from __future__ import annotations

from dataclasses import dataclass

from sonarnav.config.schema import check_ranges, param, register_group

STUCK_CHOICES = ("none", "forward", "pan")


@register_group("faults")
@dataclass(frozen=True)
class FaultConfig:
    """Sensor faults injected into the simulation (``sensing.faults``) and the on-board
    monitor that detects them and degrades safely (``onboard.monitor``). With the defaults
    no fault is injected and the monitor changes nothing."""

    onset_s: float = param(0.0, "s", "time at which every configured fault begins", 0, 36000)
    stuck_sonar: str = param("none", "", "this sonar reports faults.stuck_range_m whatever "
                             "it sees", choices=STUCK_CHOICES)
    stuck_range_m: float = param(3.0, "m", "the range a stuck sonar keeps reporting",
                                 0, 20, open_lo=True)
    dead_pan: bool = param(False, "", "the pan servo is dead: the panning beam stays at "
                           "faults.pan_stuck_deg from forward")
    pan_stuck_deg: float = param(0.0, "deg", "where a dead pan servo holds the beam "
                                 "(+ left)", -180, 180)
    dropout_rate_hz: float = param(0.0, "1/s", "mean rate of dropout bursts (Poisson), in "
                                   "which the forward and panning sonars return nothing",
                                   0, 100)
    dropout_burst_s: float = param(1.0, "s", "length of one dropout burst", 0, 600)
    crosstalk_p: float = param(0.0, "", "probability that a horizontal sonar reports the "
                               "other one's echo (cross-talk)", 0, 1)
    downward_failed: bool = param(False, "", "the downward (altitude) sonar returns nothing")
    failsafe: bool = param(False, "", "run the sensor monitor: quarantine a stuck or "
                           "cross-talking sonar, slow down, hover through dropouts, land "
                           "in place (outcome failsafe) without altitude (off by default: "
                           "on healthy sensors its cross-talk watch can fire and alter a "
                           "flight)")

    def __post_init__(self) -> None:
        check_ranges(self)

    @property
    def any(self) -> bool:
        """Whether any fault is injected."""
        return (self.stuck_sonar != "none" or self.dead_pan or self.dropout_rate_hz > 0
                or self.crosstalk_p > 0 or self.downward_failed)
