"""Typed, validated parameter sets with units in their names, and presets.

(Over 400 lines: the five parameter groups, each a short dataclass, belong together.)

Every group is a frozen dataclass; derived values (turn radius, r_obs, …) are properties,
never stored defaults. ``Config.from_dict`` rejects unknown keys with a suggestion, and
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

import yaml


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
class VehicleConfig:
    """AscTec Hummingbird at constant altitude (thesis §2.1, §4.2)."""

    max_speed_mps: float = 1.524          # 5 ft/s, thesis §4.2
    max_yaw_rate_deg_s: float = 60.0      # thesis §4.2
    max_accel_mps2: float = 2.5           # thesis silent; ≈ 15° of tilt, well within a
    #                                       Hummingbird: bounds the whole horizontal
    #                                       acceleration, along-track and v·ω across
    max_yaw_accel_deg_s2: float = 360.0   # thesis silent; 60 °/s reached in 1/6 s
    radius_m: float = 0.27                # r_quadrotor, Hummingbird span ≈ 0.54 m
    altitude_m: float = 1.0               # held altitude after take-off (thesis silent)
    altitude_gain_per_s: float = 2.0      # P gain of the altitude-hold loop
    altitude_disturbance_mps: float = 0.05  # std of vertical gust velocity, m/s

    def __post_init__(self) -> None:
        for name in ("max_speed_mps", "max_yaw_rate_deg_s", "max_accel_mps2",
                     "max_yaw_accel_deg_s2", "radius_m", "altitude_m", "altitude_gain_per_s"):
            value = getattr(self, name)
            _check(math.isfinite(value) and value > 0,
                   f"vehicle.{name} must be a positive number, got {value!r}")
        _check(self.altitude_disturbance_mps >= 0,
               "vehicle.altitude_disturbance_mps must be >= 0, "
               f"got {self.altitude_disturbance_mps!r}")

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

    min_range_m: float = 0.1524           # 6 in
    max_range_m: float = 6.096            # 20 ft
    quantum_m: float = 0.0254             # 1 in resolution
    half_angle_deg: float = 30.0          # beam expands 30° from the centre line ...
    max_width_m: float = 0.6096           # ... until it is 2 ft wide, then stays 2 ft wide
    period_s: float = 0.05                # one reading per sonar every 50 ms: the EZ4's
    #                                       49 ms, rounded up to whole 10 ms physics ticks
    noise_frac: float = 0.01              # Gaussian range noise σ = 1 % of range
    p_miss: float = 0.02                  # probability an echo is missed (thesis silent)
    p_spurious: float = 0.01              # probability of a spurious return (thesis silent)
    pan_limit_deg: float = 90.0           # the panning sonar sweeps ±90° about forward
    pan_rate_deg_s: float = 180.0         # sweep rate (thesis silent): one sweep per second

    def __post_init__(self) -> None:
        _check(0 < self.min_range_m < self.max_range_m,
               f"sonar ranges must satisfy 0 < min_range_m < max_range_m, got "
               f"{self.min_range_m!r} and {self.max_range_m!r}")
        for name in ("quantum_m", "max_width_m", "period_s", "pan_rate_deg_s"):
            value = getattr(self, name)
            _check(math.isfinite(value) and value > 0,
                   f"sonar.{name} must be a positive number, got {value!r}")
        _check(0 < self.half_angle_deg < 90,
               f"sonar.half_angle_deg must be in (0, 90), got {self.half_angle_deg!r}")
        _check(0 <= self.pan_limit_deg <= 180,
               f"sonar.pan_limit_deg must be in [0, 180], got {self.pan_limit_deg!r}")
        _check(self.noise_frac >= 0, f"sonar.noise_frac must be >= 0, got {self.noise_frac!r}")
        for name in ("p_miss", "p_spurious"):
            value = getattr(self, name)
            _check(0 <= value <= 1, f"sonar.{name} must be a probability in [0, 1], "
                                    f"got {value!r}")

    @property
    def half_angle(self) -> float:
        """Beam half-angle (rad)."""
        return math.radians(self.half_angle_deg)


# Inverse sensor models of the certainty grid (``grid.model``).
GRID_MODELS = ("voting", "carving")


@dataclass(frozen=True)
class GridConfig:
    """Certainty grid of chapter 3 (voting and de-voting)."""

    cell_m: float = 0.15          # thesis silent; a quarter of the 2 ft beam width
    vote_up: int = 1              # votes added to each cell on the return arc
    vote_down: int = 1            # votes removed from each cell in front of the arc
    c_max: int = 20               # maximum certainty (thesis §3.1)
    threshold: int = 10           # occupied at >= threshold (thesis §3.1)
    initial: int = 9              # just below the threshold: unknown (thesis §3.2)
    devote_on_miss: bool = True   # with no return, de-vote the beam out to max range (an
    #                               addition: the thesis de-votes only in front of a return;
    #                               off in thesis-literal). The brake's "unexplored" test
    #                               (planner.brake_unknown) does not depend on it: a beam
    #                               marks the cells it covers as explored either way
    margin_m: float = 1.0         # the grid extends this far beyond the world bounds
    model: str = "voting"         # inverse sensor model (GRID_MODELS): "voting" is the
    #                               thesis's (§3.1–3.2); "carving" votes only the part of
    #                               a return arc not seen free by other beams
    #                               (mapping/carving.py)
    carve_free: int = 2           # carving: an arc cell is carved (no longer voted) once
    carve_ratio: int = 8          # seen free by >= carve_free returns' beams and by at
    #                               least one per carve_ratio returns that voted it

    def __post_init__(self) -> None:
        _check(math.isfinite(self.cell_m) and self.cell_m > 0,
               f"grid.cell_m must be a positive number of metres, got {self.cell_m!r}")
        _check(self.vote_up >= 0 and self.vote_down >= 0,
               "grid.vote_up and grid.vote_down must be >= 0")
        _check(0 < self.threshold <= self.c_max,
               f"grid.threshold must be in (0, c_max={self.c_max}], got {self.threshold!r}")
        _check(0 <= self.initial <= self.c_max,
               f"grid.initial must be in [0, c_max={self.c_max}], got {self.initial!r}")
        _check(self.c_max <= 127, f"grid.c_max must be <= 127, got {self.c_max!r}")
        _check(math.isfinite(self.margin_m) and self.margin_m >= 0,
               f"grid.margin_m must be a finite number >= 0, got {self.margin_m!r}")
        _check(self.initial < self.threshold,
               f"grid.initial must be below grid.threshold={self.threshold} (unknown cells "
               f"start just below it, thesis §3.2), got {self.initial!r}")
        _check(self.model in GRID_MODELS,
               f"grid.model must be one of {', '.join(GRID_MODELS)}, got {self.model!r}")
        _check(isinstance(self.carve_free, int) and 1 <= self.carve_free <= 255,
               f"grid.carve_free must be a whole number in [1, 255], got "
               f"{self.carve_free!r}")
        _check(isinstance(self.carve_ratio, int) and self.carve_ratio >= 1,
               f"grid.carve_ratio must be a whole number >= 1, got {self.carve_ratio!r}")


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of VFF, VFH, VFH+ and VFH* (thesis chapter 4).

    All planners read the same object, so a comparison shares its parameters.
    """

    # --- active window and histogram (§4.1)
    n_sectors: int = 72               # K sectors of α = 5°
    window_cells: int = 33            # w_s, odd (VFH paper)
    smoothing_l: int = 5              # l of eq. 4.6 (VFH paper)
    s_max: int = 18                   # wide opening: >= s_max sectors (90°)
    # Thresholds (thesis silent): 0 means derived from the vehicle, the grid and the
    # window (``planning.histogram.thresholds``): one just-confirmed cell must block its
    # sectors from the stopping distance at v_max plus one planner period of flight plus
    # r_obs (1.19 m with the defaults: τ_high = 19,414, τ_low = τ_high / 2, VFH 8,825).
    vfh_threshold: float = 0.0        # on h'_k (4.6); 0 = derived
    # --- VFH+ (eq. 4.7–4.18)
    r_buffer_m: float = 0.15          # r_buffer of eq. 4.8
    tau_low: float = 0.0              # eq. 4.13; 0 = derived (τ_high / 2)
    tau_high: float = 0.0             # eq. 4.13; 0 = derived
    # --- costs (eq. 4.20, 4.22) and VFH* look-ahead (§4.2)
    mu1: float = 5.0
    mu2: float = 2.0
    mu3: float = 2.0
    mu1_proj: float = 5.0             # μ1' of eq. 4.22
    mu2_proj: float = 2.0             # μ2'
    mu3_proj: float = 2.0             # μ3'
    discount: float = 0.8             # λ of eq. 4.22 (VFH* paper)
    n_g: int = 5                      # look-ahead depth (thesis §5.2)
    step_m: float = 0.0               # d_s; 0 means derived: window radius / n_g
    always_search: bool = False       # run A* even when nothing blocks the target line
    # --- additions to the thesis (all off in the thesis-literal preset; docs/additions.md)
    max_expansions: int = 200         # A* expands at most this many nodes per decision;
    #                                   0 = no cap (the thesis sets none)
    hover_nodes: bool = True          # a projected node with nothing free at its speed is
    #                                   re-evaluated from hover (the vehicle can stop there)
    brake_limit: bool = True          # fly no faster than lets the vehicle stop short of
    #                                   the first obstacle ahead (the thesis's vehicle had
    #                                   no acceleration limit)
    brake_unknown: bool = True        # the brake also stops short of cells not yet
    #                                   declared free (unexplored, or echoed and not yet
    #                                   de-voted below grid.initial), not only occupied ones
    brake_travel: bool = False        # the brake also looks along the direction of travel
    #                                   (the nose), not only the commanded heading (the
    #                                   narrow-passage mode of vfh-star-global sets it)
    slow_off_nose: bool = True        # speed v_max·cos(heading error), hover beyond 90°;
    #                                   the thesis flies at v_max unless trapped (§4.2)
    goal_approach_limit: bool = True  # slow so the goal never lies inside a turning
    #                                   circle (else it can only be orbited)
    # --- VFF (eq. 4.1–4.3)
    vff_attraction: float = 1.0       # |F_a|
    vff_repulsion: float = 0.01       # gain on F_r before adding to F_a (thesis silent)
    # --- BendyRuler (ArduPilot's object avoidance, planning/bendy_ruler.py); its
    #     OA_MARGIN_MAX is r_buffer_m, the clearance VFH+ keeps (eq. 4.8)
    bendy_lookahead_m: float = 2.4    # OA_BR_LOOKAHEAD: longest probe (m); the active
    #                                   window's radius, as far as VFH* looks ahead
    bendy_cont_ratio: float = 1.5     # OA_BR_CONT_RATIO (ArduPilot's default); 0 = off
    bendy_cont_angle_deg: float = 75.0  # OA_BR_CONT_ANGLE (°, ArduPilot's default)

    def __post_init__(self) -> None:
        _check(self.n_sectors >= 4 and 360 % self.n_sectors == 0,
               f"planner.n_sectors must divide 360 (e.g. 72), got {self.n_sectors!r}")
        _check(self.window_cells >= 3 and self.window_cells % 2 == 1,
               f"planner.window_cells must be an odd integer >= 3, got {self.window_cells!r}")
        _check(self.smoothing_l >= 1, f"planner.smoothing_l must be >= 1, "
                                      f"got {self.smoothing_l!r}")
        _check(1 <= self.s_max <= self.n_sectors,
               f"planner.s_max must be in [1, n_sectors], got {self.s_max!r}")
        _check(self.vfh_threshold >= 0, "planner.vfh_threshold must be >= 0 (0 = derived)")
        _check(self.r_buffer_m >= 0, f"planner.r_buffer_m must be >= 0, "
                                     f"got {self.r_buffer_m!r}")
        _check(self.tau_low >= 0 and self.tau_high >= 0
               and (self.tau_low <= self.tau_high or self.tau_high == 0),
               f"planner thresholds must satisfy 0 <= tau_low <= tau_high (0 = derived), "
               f"got tau_low={self.tau_low!r}, tau_high={self.tau_high!r}")
        for name in ("mu1", "mu2", "mu3", "mu1_proj", "mu2_proj", "mu3_proj"):
            _check(getattr(self, name) >= 0, f"planner.{name} must be >= 0 (a cost weight), "
                                             f"got {getattr(self, name)!r}")
        _check(self.mu1 > self.mu2 + self.mu3,
               f"planner costs must be goal-oriented, mu1 > mu2 + mu3 (thesis §4.2), got "
               f"{self.mu1!r} <= {self.mu2!r} + {self.mu3!r}")
        _check(self.mu1_proj > self.mu2_proj + self.mu3_proj,
               "planner projected costs must be goal-oriented, mu1_proj > mu2_proj + "
               f"mu3_proj (thesis §4.2), got {self.mu1_proj!r} <= {self.mu2_proj!r} + "
               f"{self.mu3_proj!r}")
        _check(0 < self.discount <= 1, f"planner.discount (λ) must be in (0, 1], "
                                       f"got {self.discount!r}")
        _check(self.n_g >= 1, f"planner.n_g must be >= 1, got {self.n_g!r}")
        _check(self.step_m >= 0, f"planner.step_m must be >= 0 (0 = derived), "
                                 f"got {self.step_m!r}")
        _check(self.max_expansions >= 0, f"planner.max_expansions must be >= 0 (0 = no "
                                         f"cap), got {self.max_expansions!r}")
        _check(math.isfinite(self.bendy_lookahead_m) and self.bendy_lookahead_m > 0
               and self.bendy_cont_ratio >= 0 and 0 <= self.bendy_cont_angle_deg <= 180,
               "planner.bendy_lookahead_m must be > 0 m, bendy_cont_ratio >= 0 and "
               f"bendy_cont_angle_deg in [0, 180], got {self.bendy_lookahead_m!r}, "
               f"{self.bendy_cont_ratio!r}, {self.bendy_cont_angle_deg!r}")


@dataclass(frozen=True)
class SimConfig:
    """The multi-rate simulation loop and its end conditions."""

    physics_dt_s: float = 0.01        # kinematics and collision step
    planner_period_s: float = 0.2     # 5 Hz, the thesis's on-board target (§5.3)
    goal_tolerance_m: float = 0.3     # thesis silent
    time_limit_s: float = 180.0       # thesis silent
    trapped_time_s: float = 60.0      # no progress for this long ends the episode
    progress_m: float = 0.5           # progress = getting this much closer to the goal
    snapshot_interval_s: float = 1.0  # certainty-map snapshots in the Trace

    def __post_init__(self) -> None:
        for name in ("physics_dt_s", "planner_period_s", "goal_tolerance_m", "time_limit_s",
                     "trapped_time_s", "progress_m", "snapshot_interval_s"):
            value = getattr(self, name)
            _check(math.isfinite(value) and value > 0,
                   f"sim.{name} must be a positive number, got {value!r}")
        _check(self.planner_period_s >= self.physics_dt_s,
               "sim.planner_period_s must be >= sim.physics_dt_s")
        _check(self.time_limit_s / self.physics_dt_s <= 1e8,
               f"sim.time_limit_s / sim.physics_dt_s must be <= 1e8 ticks, got "
               f"{self.time_limit_s!r} / {self.physics_dt_s!r}")


@dataclass(frozen=True)
class RouteConfig:
    """The global layer of ``vfh-star-global`` (``planning.route``): a shortest path on the
    vehicle's own certainty grid and the sub-goal handed to the local planner; and its
    narrow-passage mode. Not used by the thesis's planners."""

    replan_s: float = 1.0             # replan at least this often (s), and at once when
    #                                   the local planner is trapped or the sub-goal is lost
    carrot_m: float = 3.0             # sub-goal: farthest seen path point within this (m)
    carrot_min_m: float = 2.0         # a nearer sub-goal is pushed out to this distance
    #                                   along its bearing (VFH* slows for a near goal)
    final_m: float = 1.0              # within this of the goal, in sight: fly straight at
    #                                   it, slowly (the enlargement may hide a goal by a wall)
    soft_m: float = 0.6               # soft cost band beyond the blocked cells (m)
    soft_weight: float = 4.0          # extra cost at the edge of the blocked band
    unknown_cost: float = 1.0         # extra cost of a cell not yet declared free
    hysteresis: float = 0.7           # cost factor near the previous path (< 1 keeps it)
    visit_cost: float = 0.2           # extra path cost per visit of a cell (memory)
    visit_m: float = 0.5              # with the goal out of reach: each visit of a cell
    #                                   counts this much (m) against heading for it
    look_s: float = 2.0               # on reaching such a cell: yaw in place this long (s)
    #                                   to look again before moving on
    narrow_ahead_m: float = 2.5       # look this far along the path for a narrow gap (m)
    narrow_margin_m: float = 0.45     # a gap narrower than 2·r_obs + this (m) is narrow:
    #                                   VFH+ leaves at most a sector or two open in it
    narrow_buffer_m: float = 0.03     # r_buffer in a gap narrower than 2·r_obs (m)
    narrow_speed_mps: float = 0.5     # speed limit through such a gap (m/s)

    def __post_init__(self) -> None:
        for name in ("replan_s", "carrot_m", "carrot_min_m", "final_m", "soft_m",
                     "narrow_ahead_m", "narrow_speed_mps"):
            value = getattr(self, name)
            _check(math.isfinite(value) and value > 0,
                   f"route.{name} must be a positive number, got {value!r}")
        for name in ("soft_weight", "unknown_cost", "visit_cost", "visit_m", "look_s",
                     "narrow_buffer_m", "narrow_margin_m"):
            value = getattr(self, name)
            _check(math.isfinite(value) and value >= 0,
                   f"route.{name} must be a number >= 0, got {value!r}")
        _check(math.isfinite(self.hysteresis) and 0 < self.hysteresis <= 1,
               f"route.hysteresis must be in (0, 1], got {self.hysteresis!r}")


GROUPS: dict[str, type] = {
    "vehicle": VehicleConfig,
    "sonar": SonarConfig,
    "grid": GridConfig,
    "planner": PlannerConfig,
    "sim": SimConfig,
    "route": RouteConfig,
}


def _unknown(kind: str, name: str, accepted) -> ConfigError:
    accepted = sorted(accepted)
    close = difflib.get_close_matches(name, accepted, n=1)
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
        except (TypeError, ValueError):
            raise ConfigError(f"{key} must be an integer, got {value!r}") from None
        if isinstance(value, bool) or not as_float.is_integer():
            raise ConfigError(f"{key} must be an integer, got {value!r}")
        return int(as_float)
    if target is float:
        if isinstance(value, bool):
            raise ConfigError(f"{key} must be a number, got {value!r}")
        try:
            return float(value)
        except (TypeError, ValueError):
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
    """All parameters of a flight: vehicle, sonar, grid, planner and simulation."""

    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    grid: GridConfig = field(default_factory=GridConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    route: RouteConfig = field(default_factory=RouteConfig)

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
        """Read a YAML config file (groups of keys, any subset) over ``base`` (default: the
        default parameters)."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"cannot read config file {path}: {exc.strerror}") from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(f"config file {path} is not valid YAML: {exc}") from None
        try:
            return (base or cls()).merged(data)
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
                data[group][key] = yaml.safe_load(raw)
            except yaml.YAMLError:
                raise ConfigError(f"override {text!r}: the value {raw!r} is not a number, "
                                  "boolean or word") from None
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
