"""``planner``: what the VFH family (VFH, VFH+, VFH*, thesis chapter 4) shares, and with it
every planner that flies on the same window, buffer and speed limits; a planner's own
parameters are a group registered beside its code (``vff``, ``bendy``, ``route``)."""

from __future__ import annotations

from dataclasses import dataclass

from sonarnav.config.schema import check_ranges, param, register_group, require

MAX_UNCAPPED_N_G = 6   # A* with no expansion cap: deeper look-ahead grows exponentially


@register_group("planner")
@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of VFH, VFH+ and VFH* (thesis chapter 4), shared by every planner.

    All planners read the same object, so a comparison shares its parameters: the
    active window, r_buffer and the speed limits of the additions serve VFF and
    BendyRuler too. Thresholds (thesis silent): 0 means derived from the vehicle, the
    grid and the window (``planning.histogram.thresholds``): one just-confirmed cell
    must block its sectors from the stopping distance at v_max plus one planner period
    of flight plus r_obs (1.19 m with the defaults: τ_high = 19,414, τ_low = τ_high / 2,
    VFH 8,825).
    """

    # --- active window and histogram (§4.1)
    n_sectors: int = param(72, "sectors", "K sectors of α = 360°/K; must divide 360", 4, 360)
    window_cells: int = param(33, "cells", "active window side w_s, odd (VFH paper)", 3, 201)
    smoothing_l: int = param(5, "sectors", "smoothing half-width l of eq. 4.6 (VFH paper)",
                             1, 90)
    s_max: int = param(18, "sectors", "wide opening: >= s_max sectors (90°)", 1, 360)
    vfh_threshold: float = param(0.0, "", "VFH threshold on h'_k (4.6); 0 = derived",
                                 0, 1e12)
    # --- VFH+ (eq. 4.7–4.18)
    r_buffer_m: float = param(0.15, "m", "safety buffer r_buffer of eq. 4.8", 0, 5)
    tau_low: float = param(0.0, "", "low hysteresis threshold of eq. 4.13; 0 = derived "
                           "(τ_high / 2)", 0, 1e12)
    tau_high: float = param(0.0, "", "high hysteresis threshold of eq. 4.13; 0 = derived",
                            0, 1e12)
    # --- costs (eq. 4.20, 4.22) and VFH* look-ahead (§4.2)
    mu1: float = param(5.0, "", "cost weight μ1 on the target direction (eq. 4.20)", 0, 1e6)
    mu2: float = param(2.0, "", "cost weight μ2 on the heading change (eq. 4.20)", 0, 1e6)
    mu3: float = param(2.0, "", "cost weight μ3 on the direction change (eq. 4.20)", 0, 1e6)
    mu1_proj: float = param(5.0, "", "projected cost weight μ1' (eq. 4.22)", 0, 1e6)
    mu2_proj: float = param(2.0, "", "projected cost weight μ2' (eq. 4.22)", 0, 1e6)
    mu3_proj: float = param(2.0, "", "projected cost weight μ3' (eq. 4.22)", 0, 1e6)
    discount: float = param(0.8, "", "discount λ of eq. 4.22 (VFH* paper)", 0, 1,
                            open_lo=True)
    n_g: int = param(5, "steps", "VFH* look-ahead depth (thesis §5.2)", 1, 12)
    step_m: float = param(0.0, "m", "projection step d_s; 0 = derived: window radius / n_g",
                          0, 10)
    always_search: bool = param(False, "", "run A* even when nothing blocks the target line")
    # --- additions to the thesis (all off in the thesis-literal preset; docs/additions.md)
    max_expansions: int = param(200, "nodes", "A* expands at most this many nodes per "
                                "decision; 0 = no cap (the thesis sets none)", 0, 100000)
    hover_nodes: bool = param(True, "", "a projected node with nothing free at its speed is "
                              "re-evaluated from hover (the vehicle can stop there)")
    brake_limit: bool = param(True, "", "fly no faster than lets the vehicle stop short of "
                              "the first obstacle ahead")
    brake_unknown: bool = param(True, "", "the brake also stops short of cells not yet "
                                "declared free (unexplored, or echoed and not yet de-voted)")
    brake_travel: bool = param(False, "", "the brake also looks along the direction of "
                               "travel (the nose), not only the commanded heading "
                               "(vfh-star-global sets it)")
    slow_off_nose: bool = param(True, "", "speed v_max·cos(heading error), hover beyond 90° "
                                "(the thesis flies at v_max unless trapped)")
    goal_approach_limit: bool = param(True, "", "slow so the goal never lies inside a "
                                      "turning circle (else it can only be orbited)")

    def __post_init__(self) -> None:
        check_ranges(self)
        require(360 % self.n_sectors == 0,
                f"planner.n_sectors must divide 360 (e.g. 72), got {self.n_sectors!r}")
        require(self.window_cells % 2 == 1,
                f"planner.window_cells must be an odd integer >= 3, got "
                f"{self.window_cells!r}")
        require(2 * self.smoothing_l + 1 <= self.n_sectors,
                f"planner.smoothing_l must be <= (n_sectors - 1) / 2 = "
                f"{(self.n_sectors - 1) // 2}, got {self.smoothing_l!r}")
        require(self.s_max <= self.n_sectors,
                f"planner.s_max must be in [1, n_sectors], got {self.s_max!r}")
        require(self.tau_low <= self.tau_high or self.tau_high == 0,
                f"planner thresholds must satisfy 0 <= tau_low <= tau_high (0 = derived), "
                f"got tau_low={self.tau_low!r}, tau_high={self.tau_high!r}")
        require(self.mu1 > self.mu2 + self.mu3,
                f"planner costs must be goal-oriented, mu1 > mu2 + mu3 (thesis §4.2), got "
                f"{self.mu1!r} <= {self.mu2!r} + {self.mu3!r}")
        require(self.mu1_proj > self.mu2_proj + self.mu3_proj,
                "planner projected costs must be goal-oriented, mu1_proj > mu2_proj + "
                f"mu3_proj (thesis §4.2), got {self.mu1_proj!r} <= {self.mu2_proj!r} + "
                f"{self.mu3_proj!r}")
        require(self.max_expansions > 0 or self.n_g <= MAX_UNCAPPED_N_G,
                f"planner.n_g must be <= {MAX_UNCAPPED_N_G} when planner.max_expansions is "
                f"0 (no cap on the A* search), got n_g={self.n_g!r}")
