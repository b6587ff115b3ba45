"""``sonar``: the LV-MaxSonar-EZ4 model (thesis §2.2, §3.1; EZ4 datasheet)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from sonarnav.config.schema import check_ranges, param, register_group, require


@register_group("sonar")
@dataclass(frozen=True)
class SonarConfig:
    """LV-MaxSonar-EZ4 model (thesis §2.2, §3.1; EZ4 datasheet)."""

    min_range_m: float = param(0.1524, "m", "shortest range reported: 6 in", 0, 5,
                               open_lo=True)
    max_range_m: float = param(6.096, "m", "longest range reported: 20 ft", 0, 20,
                               open_lo=True)
    quantum_m: float = param(0.0254, "m", "range resolution: 1 in", 1e-4, 1)
    half_angle_deg: float = param(30.0, "deg", "the beam expands this far from its centre "
                                  "line ...", 0, 90, open_lo=True, open_hi=True)
    max_width_m: float = param(0.6096, "m", "... until it is this wide (2 ft), then stays "
                               "this wide", 0, 5, open_lo=True)
    # the EZ4's 49 ms, rounded up to whole 10 ms physics ticks
    period_s: float = param(0.05, "s", "time between readings of one sonar", 0.001, 10)
    noise_frac: float = param(0.01, "", "Gaussian range noise σ as a fraction of range",
                              0, 1)
    p_miss: float = param(0.02, "", "probability an echo is missed (thesis silent)", 0, 1)
    p_spurious: float = param(0.01, "", "probability of a spurious return (thesis silent)",
                              0, 1)
    pan_limit_deg: float = param(90.0, "deg", "the panning sonar sweeps ± this about "
                                 "forward", 0, 180)
    pan_rate_deg_s: float = param(180.0, "deg/s", "sweep rate of the panning sonar (thesis "
                                  "silent): one sweep per second", 0, 3600, open_lo=True)

    def __post_init__(self) -> None:
        check_ranges(self)
        require(self.min_range_m < self.max_range_m,
                f"sonar ranges must satisfy 0 < min_range_m < max_range_m, got "
                f"{self.min_range_m!r} and {self.max_range_m!r}")

    @property
    def half_angle(self) -> float:
        """Beam half-angle (rad)."""
        return math.radians(self.half_angle_deg)
