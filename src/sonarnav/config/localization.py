"""``localization``: where the on-board stack's pose comes from (``sonarnav.localization``),
and the parameters of the map-based corrections."""

from __future__ import annotations

from dataclasses import dataclass

from sonarnav.config.schema import check_ranges, param, register_group, require

LOCALIZATION_METHODS = ("truth", "dead-reckoning", "nn-correction", "particle-filter")


@register_group("localization", stored_default=False)
@dataclass(frozen=True)
class LocalizationConfig:
    """The pose estimator of the on-board stack. ``truth`` (the default) is the thesis's
    assumption, a perfect positioning system: the estimate is the true pose, bit for bit.
    The others dead-reckon on the odometry (``odometry``) and, but for
    ``dead-reckoning``, correct the pose against the vehicle's own map."""

    method: str = param("truth", "", "the pose estimator: truth (a perfect positioning "
                        "system, as the thesis assumes), dead-reckoning (odometry alone), "
                        "nn-correction (odometry corrected by matching sonar returns to the "
                        "nearest mapped obstacles, thesis ch. 6) or particle-filter",
                        choices=LOCALIZATION_METHODS)
    window: int = param(40, "returns", "nn-correction: the latest returns of both sonars "
                        "matched together", 4, 1000)
    match_every: int = param(10, "returns", "nn-correction: match once every this many "
                             "returns", 1, 1000)
    gate_m: float = param(0.3, "m", "a return whose range differs from the map's by more "
                          "than this is not matched", 0.01, 5)
    sharp_votes: int = param(14, "votes", "only cells with at least this many votes (seen "
                             "from several places) are matched against", 1, 127)
    sigma_m: float = param(0.05, "m", "σ of a matched range (at least; 1 % of the range "
                           "beyond 5 m)", 1e-3, 1)
    iterations: int = param(3, "", "nn-correction: Gauss–Newton steps of a match", 1, 20)
    match_yaw: bool = param(False, "", "nn-correction: the returns' levers along the track "
                            "correct the yaw directly (off: the returns fix the position, the "
                            "yaw follows through the filter; over a 1 s window the levers "
                            "are short and the yaw they give noisy)")
    min_returns: int = param(8, "returns", "a match needs at least this many returns to "
                             "match", 3, 1000)
    particles: int = param(300, "particles", "particle-filter: particles", 10, 100000)
    pf_sigma_m: float = param(0.2, "m", "particle-filter: σ of a return's range residual "
                              "(wider than a range's own noise: the returns of a window "
                              "share the map's errors; AMCL's sigma_hit)", 1e-3, 5)
    pf_gate_m: float = param(0.5, "m", "particle-filter: a residual beyond this counts as "
                             "this (an echo the map cannot explain)", 0.01, 5)
    pf_every: int = param(4, "returns", "particle-filter: weigh the particles once every "
                          "this many returns", 1, 1000)

    def __post_init__(self) -> None:
        check_ranges(self)
        require(self.min_returns <= self.window,
                f"localization.min_returns ({self.min_returns}) must be <= "
                f"localization.window ({self.window})")
