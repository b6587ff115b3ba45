"""Typed, validated parameter sets with units in their names, and presets.

(Over 600 lines: the seven parameter groups, each a short dataclass whose fields carry
their unit, range and meaning, belong together with the range checks they share.)

Every group is a frozen dataclass; derived values (turn radius, r_obs, …) are properties,
never stored defaults. Every field is a ``param`` with its unit, accepted range and
one-line meaning; ``check_ranges`` refuses values outside the range (or not finite)
whenever a group is built, and ``sonarnav config show`` prints all three.
``Config.from_dict`` rejects unknown keys with a suggestion, and
``Config.with_overrides(["planner.mu1=6"])`` is what the command line uses.

The defaults are the ``thesis`` preset (DESIGN.md, "Defaults"). Where the thesis is
silent the choice is documented next to the field.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from sonarnav.safeload import InputError, load_document, load_yaml


class ConfigError(ValueError):
    """A parameter set, key or value that is not accepted; the message says why."""


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


def whole_ticks(period_s: float, dt_s: float, key: str) -> int:
    """``period_s`` as a whole number of physics ticks of ``dt_s`` (s); ``key`` names the
    parameter in the error raised when it is not one (to within 1e-6 of a tick)."""
    ticks = round(period_s / dt_s)
    if ticks < 1 or abs(period_s / dt_s - ticks) > 1e-6:
        raise ConfigError(f"{key} ({period_s!r} s) must be a whole number of physics ticks "
                          f"of sim.physics_dt_s ({dt_s!r} s), e.g. "
                          f"{max(ticks, 1) * dt_s:g} s")
    return ticks


@dataclass(frozen=True)
class Range:
    """The accepted values of a number parameter: ``lo``/``hi`` bounds (None = none),
    each inclusive unless ``open_lo``/``open_hi``; always finite."""

    lo: float | None = None
    hi: float | None = None
    open_lo: bool = False
    open_hi: bool = False

    def __contains__(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.lo is not None and (value <= self.lo if self.open_lo else value < self.lo):
            return False
        return not (self.hi is not None
                    and (value >= self.hi if self.open_hi else value > self.hi))

    def __str__(self) -> str:
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        return f"{'(' if self.open_lo or self.lo is None else '['}{lo}, {hi}" \
               f"{')' if self.open_hi or self.hi is None else ']'}"


def param(default: Any, unit: str, meaning: str, lo: float | None = None,
          hi: float | None = None, *, open_lo: bool = False, open_hi: bool = False,
          choices: tuple[str, ...] | None = None) -> Any:
    """A config field with its unit, one-line meaning and accepted range (for numbers) or
    ``choices`` (for words); ``check_ranges`` enforces them and ``sonarnav config show``
    prints all three."""
    accepted = None if isinstance(default, bool | str) else Range(lo, hi, open_lo, open_hi)
    return field(default=default, metadata={"unit": unit, "meaning": meaning,
                                            "range": accepted, "choices": choices})


def describe(f: dataclasses.Field) -> dict[str, Any]:
    """``{"unit", "range", "meaning"}`` of a field as ``sonarnav config show`` prints it."""
    accepted = f.metadata.get("range")
    if accepted is None:
        choices = f.metadata.get("choices")
        accepted = " | ".join(choices) if choices else "true | false"
    return {"unit": f.metadata.get("unit", ""), "range": str(accepted),
            "meaning": f.metadata.get("meaning", "")}


def check_ranges(group: str, values: Any) -> None:
    """Raise ``ConfigError`` for any field of the dataclass ``values`` outside its range,
    not finite, or (``int`` fields) not a whole number; the message names ``group.key``."""
    for f in fields(values):
        value = getattr(values, f.name)
        accepted = f.metadata.get("range")
        choices = f.metadata.get("choices")
        key = f"{group}.{f.name}"
        if choices is not None and value not in choices:
            raise ConfigError(f"{key} must be one of {', '.join(choices)}, got {value!r}")
        if accepted is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{key} must be a number, got {value!r}")
        if value not in accepted:
            unit = f" {f.metadata['unit']}" if f.metadata.get("unit") else ""
            raise ConfigError(f"{key} must be a finite number in {accepted}{unit}, "
                              f"got {value!r}")


@dataclass(frozen=True)
class VehicleConfig:
    """AscTec Hummingbird at constant altitude (thesis §2.1, §4.2)."""

    max_speed_mps: float = param(1.524, "m/s", "maximum forward speed: 5 ft/s (thesis §4.2)",
                                 0, 20, open_lo=True)
    max_yaw_rate_deg_s: float = param(60.0, "deg/s", "maximum yaw rate (thesis §4.2)",
                                      0, 720, open_lo=True)
    # thesis silent; ≈ 15° of tilt, well within a Hummingbird
    max_accel_mps2: float = param(2.5, "m/s²", "bound on the whole horizontal acceleration, "
                                  "along-track and v·ω across (thesis silent)", 0.05, 50)
    max_yaw_accel_deg_s2: float = param(360.0, "deg/s²", "maximum yaw acceleration: 60 °/s "
                                        "reached in 1/6 s (thesis silent)", 1, 36000)
    radius_m: float = param(0.27, "m", "body radius r_quadrotor (Hummingbird span ≈ 0.54 m)",
                            0.01, 5)
    altitude_m: float = param(1.0, "m", "altitude held after take-off (thesis silent)",
                              0.2, 6)
    altitude_gain_per_s: float = param(2.0, "1/s", "P gain of the altitude-hold loop",
                                       0, 100, open_lo=True)
    altitude_disturbance_mps: float = param(0.05, "m/s", "std of vertical gust velocity",
                                            0, 5)

    def __post_init__(self) -> None:
        check_ranges("vehicle", self)

    @property
    def max_yaw_rate(self) -> float:
        """Maximum yaw rate ω_max (rad/s)."""
        return math.radians(self.max_yaw_rate_deg_s)

    @property
    def max_yaw_accel(self) -> float:
        """Maximum yaw acceleration (rad/s²)."""
        return math.radians(self.max_yaw_accel_deg_s2)

    def turn_radius_m(self, speed_mps: float) -> float:
        """r_t (m), the tightest turn at forward speed v (m/s): v / ω_max (thesis §4.2),
        or v² / a_max where the acceleration limit binds first (not at the defaults)."""
        v = max(speed_mps, 0.0)
        return max(v / self.max_yaw_rate, v * v / self.max_accel_mps2)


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
        check_ranges("sonar", self)
        _check(self.min_range_m < self.max_range_m,
               f"sonar ranges must satisfy 0 < min_range_m < max_range_m, got "
               f"{self.min_range_m!r} and {self.max_range_m!r}")

    @property
    def half_angle(self) -> float:
        """Beam half-angle (rad)."""
        return math.radians(self.half_angle_deg)


# Inverse sensor models of the certainty grid (``grid.model``).
GRID_MODELS = ("voting", "carving")


@dataclass(frozen=True)
class GridConfig:
    """Certainty grid of chapter 3 (voting and de-voting)."""

    cell_m: float = param(0.15, "m", "cell side (thesis silent): a quarter of the 2 ft beam "
                          "width (vfh-star-global: route.map_cell_m)", 0.02, 2)
    vote_up: int = param(1, "votes", "votes added to each cell on the return arc", 0, 127)
    vote_down: int = param(1, "votes", "votes removed from each cell in front of the arc",
                           0, 127)
    c_max: int = param(20, "votes", "maximum certainty (thesis §3.1)", 1, 127)
    threshold: int = param(10, "votes", "occupied at >= threshold (thesis §3.1)", 1, 127)
    initial: int = param(9, "votes", "initial certainty, just below the threshold: unknown "
                         "(thesis §3.2)", 0, 127)
    # an addition: the thesis de-votes only in front of a return; off in thesis-literal.
    # The brake's "unexplored" test (planner.brake_unknown) does not depend on it: a beam
    # marks the cells it covers as explored either way
    devote_on_miss: bool = param(True, "", "with no return, de-vote the beam out to max "
                                 "range (an addition)")
    # not in the thesis; off by default and in thesis-literal (vfh-star-global: on)
    miss_shadow: bool = param(False, "", "with devote_on_miss: a missed echo de-votes only "
                              "cells a return has voted that no occupied cell hides from the "
                              "sonar (a room behind a wall stays unknown)")
    margin_m: float = param(1.0, "m", "the grid extends this far beyond the world bounds",
                            0, 50)
    model: str = param("voting", "", "inverse sensor model: voting (the thesis's, §3.1–3.2) "
                       "or carving (votes only the part of a return arc not seen free by "
                       "other beams, mapping/carving.py)", choices=GRID_MODELS)
    carve_free: int = param(2, "returns", "carving: an arc cell is no longer voted once seen "
                            "free by at least this many returns' beams ...", 1, 255)
    carve_ratio: int = param(8, "", "... and by at least one per carve_ratio returns that "
                             "voted it", 1, 1000)

    def __post_init__(self) -> None:
        check_ranges("grid", self)
        _check(self.threshold <= self.c_max,
               f"grid.threshold must be in (0, c_max={self.c_max}], got {self.threshold!r}")
        _check(self.initial <= self.c_max,
               f"grid.initial must be in [0, c_max={self.c_max}], got {self.initial!r}")
        _check(self.initial < self.threshold,
               f"grid.initial must be below grid.threshold={self.threshold} (unknown cells "
               f"start just below it, thesis §3.2), got {self.initial!r}")
        _check(isinstance(self.carve_free, int) and 1 <= self.carve_free <= 255,
               f"grid.carve_free must be a whole number in [1, 255], got "
               f"{self.carve_free!r}")
        _check(isinstance(self.carve_ratio, int) and self.carve_ratio >= 1,
               f"grid.carve_ratio must be a whole number >= 1, got {self.carve_ratio!r}")


MAX_UNCAPPED_N_G = 6   # A* with no expansion cap: deeper look-ahead grows exponentially


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of VFF, VFH, VFH+ and VFH* (thesis chapter 4).

    All planners read the same object, so a comparison shares its parameters.
    Thresholds (thesis silent): 0 means derived from the vehicle, the grid and the window
    (``planning.histogram.thresholds``): one just-confirmed cell must block its sectors
    from the stopping distance at v_max plus one planner period of flight plus r_obs
    (1.19 m with the defaults: τ_high = 19,414, τ_low = τ_high / 2, VFH 8,825).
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
    # --- VFF (eq. 4.1–4.3)
    vff_attraction: float = param(1.0, "", "VFF attraction |F_a| (eq. 4.2)", 0, 1e6)
    vff_repulsion: float = param(0.01, "", "VFF gain on F_r before adding to F_a (thesis "
                                 "silent)", 0, 1e6)
    # --- BendyRuler (ArduPilot's object avoidance, planning/bendy_ruler.py); its
    #     OA_MARGIN_MAX is r_buffer_m, the clearance VFH+ keeps (eq. 4.8)
    bendy_lookahead_m: float = param(2.4, "m", "BendyRuler OA_BR_LOOKAHEAD: longest probe "
                                     "(the active window's radius)", 0, 50, open_lo=True)
    bendy_cont_ratio: float = param(1.5, "", "BendyRuler OA_BR_CONT_RATIO (ArduPilot's "
                                    "default); 0 = off", 0, 100)
    bendy_cont_angle_deg: float = param(75.0, "deg", "BendyRuler OA_BR_CONT_ANGLE "
                                        "(ArduPilot's default)", 0, 180)

    def __post_init__(self) -> None:
        check_ranges("planner", self)
        _check(360 % self.n_sectors == 0,
               f"planner.n_sectors must divide 360 (e.g. 72), got {self.n_sectors!r}")
        _check(self.window_cells % 2 == 1,
               f"planner.window_cells must be an odd integer >= 3, got {self.window_cells!r}")
        _check(2 * self.smoothing_l + 1 <= self.n_sectors,
               f"planner.smoothing_l must be <= (n_sectors - 1) / 2 = "
               f"{(self.n_sectors - 1) // 2}, got {self.smoothing_l!r}")
        _check(self.s_max <= self.n_sectors,
               f"planner.s_max must be in [1, n_sectors], got {self.s_max!r}")
        _check(self.tau_low <= self.tau_high or self.tau_high == 0,
               f"planner thresholds must satisfy 0 <= tau_low <= tau_high (0 = derived), "
               f"got tau_low={self.tau_low!r}, tau_high={self.tau_high!r}")
        _check(self.mu1 > self.mu2 + self.mu3,
               f"planner costs must be goal-oriented, mu1 > mu2 + mu3 (thesis §4.2), got "
               f"{self.mu1!r} <= {self.mu2!r} + {self.mu3!r}")
        _check(self.mu1_proj > self.mu2_proj + self.mu3_proj,
               "planner projected costs must be goal-oriented, mu1_proj > mu2_proj + "
               f"mu3_proj (thesis §4.2), got {self.mu1_proj!r} <= {self.mu2_proj!r} + "
               f"{self.mu3_proj!r}")
        _check(self.max_expansions > 0 or self.n_g <= MAX_UNCAPPED_N_G,
               f"planner.n_g must be <= {MAX_UNCAPPED_N_G} when planner.max_expansions is "
               f"0 (no cap on the A* search), got n_g={self.n_g!r}")


MAX_TICKS_PER_EPISODE = 1_000_000   # sim.time_limit_s / sim.physics_dt_s at most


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
        check_ranges("sim", self)
        _check(self.planner_period_s >= self.physics_dt_s,
               "sim.planner_period_s must be >= sim.physics_dt_s")
        _check(self.time_limit_s / self.physics_dt_s <= MAX_TICKS_PER_EPISODE,
               f"sim.time_limit_s / sim.physics_dt_s must be <= {MAX_TICKS_PER_EPISODE:,} "
               f"ticks per episode, got {self.time_limit_s!r} / {self.physics_dt_s!r}")


STUCK_CHOICES = ("none", "forward", "pan")


@dataclass(frozen=True)
class FaultConfig:
    """Sensor faults injected into the simulation (``sensing.faults``) and the on-board
    monitor that detects them and degrades safely (``sim.failsafe``). With the defaults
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
        check_ranges("faults", self)

    @property
    def any(self) -> bool:
        """Whether any fault is injected."""
        return (self.stuck_sonar != "none" or self.dead_pan or self.dropout_rate_hz > 0
                or self.crosstalk_p > 0 or self.downward_failed)


@dataclass(frozen=True)
class RouteConfig:
    """The global layer of ``vfh-star-global`` (``planning.route``): a shortest path on the
    vehicle's own certainty grid and the sub-goal handed to the local planner; and its
    narrow-passage mode. Not used by the thesis's planners."""

    # the map the route and its local planner use: finer cells and carving keep 0.9-1.2 m
    # doors open through the jambs' smear, and a missed echo no longer declares the space
    # behind a wall free (the route would cut through the wall's first unmapped cell)
    map_cell_m: float = param(0.075, "m", "vfh-star-global maps on cells of this side "
                              "(instead of grid.cell_m)", 0.02, 2)
    map_miss_shadow: bool = param(True, "", "vfh-star-global: grid.miss_shadow for its map")
    map_model: str = param("carving", "", "vfh-star-global: grid.model for its map (carving "
                           "keeps doors open that the jambs' arcs would close)",
                           choices=GRID_MODELS)
    replan_s: float = param(1.0, "s", "replan at least this often, and at once when the "
                            "local planner is trapped or the sub-goal is lost", 0.1, 60)
    carrot_m: float = param(3.0, "m", "sub-goal: the farthest seen path point within this",
                            0.2, 50)
    carrot_min_m: float = param(2.0, "m", "a nearer sub-goal is pushed out to this distance "
                                "along its bearing (VFH* slows for a near goal)", 0.1, 50)
    final_m: float = param(1.0, "m", "within this of the goal, in sight: fly straight at it, "
                           "slowly", 0, 10)
    soft_m: float = param(0.6, "m", "soft cost band beyond the blocked cells and the edge of "
                          "the unexplored", 0.01, 10)
    soft_weight: float = param(4.0, "", "extra cost at the edge of the blocked band", 0, 1e3)
    unknown_cost: float = param(1.0, "", "extra cost of a cell not yet declared free", 0,
                                1e3)
    hysteresis: float = param(0.7, "", "cost factor near the previous path (< 1 keeps it)",
                              0, 1, open_lo=True)
    visit_cost: float = param(0.2, "", "extra path cost per visit of a cell (memory)", 0,
                              1e3)
    visit_m: float = param(0.5, "m", "goal out of reach: each visit of a cell counts this "
                           "much against heading for it", 0, 100)
    look_s: float = param(2.0, "s", "on reaching such a cell: yaw in place this long to look "
                          "again", 0, 60)
    narrow_ahead_m: float = param(2.5, "m", "look this far along the path for a narrow gap",
                                  0.1, 20)
    narrow_margin_m: float = param(0.45, "m", "a gap narrower than 2·r_obs + this is "
                                   "narrow: VFH+ leaves a sector or two open in it", 0, 5)
    narrow_buffer_m: float = param(0.03, "m", "clearance kept beyond the vehicle radius "
                                   "when following the route through a narrow gap", 0, 1)
    narrow_speed_mps: float = param(0.5, "m/s", "speed limit through a narrow gap", 0.01, 10)

    def __post_init__(self) -> None:
        check_ranges("route", self)


GROUPS: dict[str, type] = {
    "vehicle": VehicleConfig,
    "sonar": SonarConfig,
    "grid": GridConfig,
    "planner": PlannerConfig,
    "sim": SimConfig,
    "route": RouteConfig,
    "faults": FaultConfig,
}


def _unknown(kind: str, name: str, accepted) -> ConfigError:
    accepted = sorted(accepted)
    close = difflib.get_close_matches(str(name), accepted, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return ConfigError(f"unknown {kind} {name!r}{hint} (accepted: {', '.join(accepted)})")


def _coerce(group: str, f: dataclasses.Field, value: Any) -> Any:
    key = f"{group}.{f.name}"
    target = f.type if isinstance(f.type, type) else {"float": float, "int": int,
                                                      "bool": bool}.get(str(f.type), str)
    if target is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "yes", "1", "on"):
            return True
        if isinstance(value, str) and value.lower() in ("false", "no", "0", "off"):
            return False
        raise ConfigError(f"{key} must be true or false, got {value!r}")
    if target is int:
        try:
            as_float = float(value)
        except (TypeError, ValueError, OverflowError):
            raise ConfigError(f"{key} must be an integer, got {value!r}") from None
        if isinstance(value, bool) or not as_float.is_integer():
            raise ConfigError(f"{key} must be an integer, got {value!r}")
        return int(as_float)
    if target is float:
        if isinstance(value, bool):
            raise ConfigError(f"{key} must be a number, got {value!r}")
        try:
            return float(value)
        except (TypeError, ValueError, OverflowError):
            raise ConfigError(f"{key} must be a number, got {value!r}") from None
    return value


def _build(group: str, cls: type, values: dict[str, Any]):
    if not isinstance(values, dict):
        raise ConfigError(f"config group {group!r} must be a mapping of keys to values")
    known = {f.name: f for f in fields(cls)}
    for name in values:
        if name not in known:
            raise _unknown(f"key in group {group!r}", name, known)
    return cls(**{name: _coerce(group, known[name], v) for name, v in values.items()})


@dataclass(frozen=True)
class Config:
    """All parameters of a flight: vehicle, sonar, grid, planner, simulation and the
    injected sensor faults."""

    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    grid: GridConfig = field(default_factory=GridConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    route: RouteConfig = field(default_factory=RouteConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)

    def __post_init__(self) -> None:
        dt = self.sim.physics_dt_s
        whole_ticks(self.sonar.period_s, dt, "sonar.period_s")
        whole_ticks(self.sim.planner_period_s, dt, "sim.planner_period_s")

    @property
    def r_obs_m(self) -> float:
        """r_obs = r_quadrotor + r_buffer (m), eq. 4.8: how far the planners keep the
        vehicle's centre from an occupied cell."""
        return self.vehicle.radius_m + self.planner.r_buffer_m

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> Config:
        """Build from ``{"planner": {"mu1": 6}, …}``; unknown groups or keys are errors."""
        data = data or {}
        if not isinstance(data, dict):
            raise ConfigError("a config must be a mapping of groups "
                              f"({', '.join(GROUPS)}) to mappings")
        for group in data:
            if group not in GROUPS:
                raise _unknown("config group", group, GROUPS)
        return cls(**{g: _build(g, GROUPS[g], v) for g, v in data.items()})

    def merged(self, data: dict[str, Any] | None) -> Config:
        """A copy with the groups and keys of ``data`` (as ``from_dict`` takes) replaced."""
        data = {} if data is None else data
        if not isinstance(data, dict):
            raise ConfigError("a config must be a mapping of groups "
                              f"({', '.join(GROUPS)}) to mappings")
        for group, values in data.items():
            if group not in GROUPS:
                raise _unknown("config group", group, GROUPS)
            if not isinstance(values, dict):
                raise ConfigError(f"config group {group!r} must be a mapping of keys to "
                                  "values")
        base = self.to_dict()
        return Config.from_dict({g: base[g] | data.get(g, {}) for g in GROUPS})

    @classmethod
    def load(cls, path: str | Path, base: Config | None = None) -> Config:
        """Read a config file over ``base`` (default: the default parameters): TOML if
        its name ends ``.toml``, else YAML; groups of keys, any subset. Errors name the
        file and the key."""
        try:
            data = load_document(path, "config file")
            return (base or cls()).merged(data)
        except InputError as exc:
            raise ConfigError(str(exc)) from None
        except ConfigError as exc:
            raise ConfigError(f"config file {path}: {exc}") from None

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Plain nested dict (YAML/JSON friendly) of every parameter."""
        return {g: dataclasses.asdict(getattr(self, g)) for g in GROUPS}

    def replace(self, **groups) -> Config:
        """A copy with whole groups replaced, e.g. ``cfg.replace(sim=SimConfig(...))``."""
        return dataclasses.replace(self, **groups)

    def with_overrides(self, assignments) -> Config:
        """A copy with ``"group.key=value"`` assignments applied (values parsed as YAML)."""
        data = self.to_dict()
        for text in assignments:
            if "=" not in text or "." not in text.split("=", 1)[0]:
                raise ConfigError(f"override {text!r} must look like group.key=value, "
                                  "e.g. planner.mu1=6")
            dotted, raw = text.split("=", 1)
            group, key = dotted.strip().split(".", 1)
            if group not in GROUPS:
                raise _unknown("config group", group, GROUPS)
            if key not in data[group]:
                raise _unknown(f"key in group {group!r}", key, data[group])
            try:
                data[group][key] = load_yaml(raw, f"--set {dotted.strip()}")
            except InputError as exc:
                raise ConfigError(str(exc)) from None
        return Config.from_dict(data)


# This project's additions to the thesis, each as the value that turns it off: the
# thesis-literal preset (docs/additions.md says what each is, why, and what it does).
THESIS_LITERAL = {
    "planner.brake_limit": False, "planner.brake_unknown": False,
    "planner.slow_off_nose": False, "planner.goal_approach_limit": False,
    "planner.hover_nodes": False, "planner.max_expansions": 0,
    "grid.devote_on_miss": False,
}

PRESETS: dict[str, Config] = {
    # the thesis's parameters plus this project's additions
    "default": Config(),
    # the thesis as printed: every addition off
    "thesis-literal": Config().with_overrides(
        [f"{key}={str(value).lower()}" for key, value in THESIS_LITERAL.items()]),
}


def preset(name: str) -> Config:
    """A named parameter set: ``default`` (the thesis's parameters with this project's
    additions) or ``thesis-literal`` (every addition off)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise _unknown("preset", name, PRESETS) from None
