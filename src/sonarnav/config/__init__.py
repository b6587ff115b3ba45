"""Typed, validated parameter sets with units in their names, and presets.

A parameter set (``Config``) is made of groups. Each group is a frozen dataclass whose
fields carry their unit, accepted range and one-line meaning (``schema.param``), checked
whenever a group is built; derived values (turn radius, r_obs, …) are properties, never
stored defaults. Two kinds of group, one mechanism (``schema``):

* the layers' groups, defined in this package and held as fields of ``Config``:
  ``vehicle``, ``sonar``, ``grid``, ``planner`` (what the VFH family shares), ``sim`` and
  ``faults``;
* the groups a planner owns, declared beside its code with ``register_group``: ``vff``
  (``planning.vff``), ``bendy`` (``planning.bendy_ruler``) and ``route``
  (``planning.route``), read typed with ``config.group(BendyRulerConfig)``. Importing
  ``sonarnav.planning`` registers them.

``groups()`` lists every group and ``sonarnav config show`` prints each key with its value,
unit, range and meaning. ``Config.from_dict`` rejects unknown keys with a suggestion,
``Config.with_overrides(["planner.mu1=6"])`` is what the command line uses, and the old
spelling of a key that moved (``schema.ALIASES``, e.g. ``planner.bendy_lookahead_m`` for
``bendy.lookahead_m``) is read everywhere.

The defaults are the ``thesis`` preset (DESIGN.md, "Defaults"). Where the thesis is
silent the choice is documented next to the field.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TypeVar

from sonarnav.config.faults import STUCK_CHOICES, FaultConfig
from sonarnav.config.grid import GRID_MODELS, GridConfig
from sonarnav.config.localization import LOCALIZATION_METHODS, LocalizationConfig
from sonarnav.config.odometry import ODOMETRY_PRESETS, PRESET_VALUES, OdometryConfig
from sonarnav.config.planner import MAX_UNCAPPED_N_G, PlannerConfig
from sonarnav.config.schema import (
    ALIASES,
    UNSTORED_AT_DEFAULT,
    ConfigError,
    Range,
    check_ranges,
    check_value,
    coerce,
    describe,
    group_name,
    param,
    register_group,
    registered_groups,
    require,
    resolve,
    stored_spelling,
    unknown,
    unknown_group,
    whole_ticks,
)
from sonarnav.config.sim import MAX_TICKS_PER_EPISODE, SimConfig
from sonarnav.config.sonar import SonarConfig
from sonarnav.config.vehicle import VehicleConfig, turn_radius
from sonarnav.safeload import InputError, load_document, load_yaml

__all__ = [
    "ALIASES",
    "GRID_MODELS",
    "GROUPS",
    "LOCALIZATION_METHODS",
    "MAX_TICKS_PER_EPISODE",
    "MAX_UNCAPPED_N_G",
    "ODOMETRY_PRESETS",
    "PRESETS",
    "PRESET_VALUES",
    "STUCK_CHOICES",
    "THESIS_LITERAL",
    "Config",
    "ConfigError",
    "FaultConfig",
    "GridConfig",
    "LocalizationConfig",
    "OdometryConfig",
    "PlannerConfig",
    "Range",
    "SimConfig",
    "SonarConfig",
    "VehicleConfig",
    "check_ranges",
    "describe",
    "group_name",
    "groups",
    "param",
    "preset",
    "register_group",
    "require",
    "turn_radius",
    "whole_ticks",
]

G = TypeVar("G")
Assigned = dict[tuple[str, str], tuple[str, Any]]   # (group, key) → (as spelled, value)


@dataclass(frozen=True)
class Config:
    """All parameters of a flight: the layers' groups (vehicle, sonar, grid, planner,
    simulation, injected sensor faults) and the registered groups of the planners.

    ``registered`` holds instances of registered groups (``schema.register_group``); it
    keeps one per group, only those that differ from the group's defaults, so that equal
    parameters give equal configs whether a group was registered before or after the
    config was made. Read any group with ``group(cls)``, replace groups with
    ``replace``.
    """

    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    grid: GridConfig = field(default_factory=GridConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)
    localization: LocalizationConfig = field(default_factory=LocalizationConfig)
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    registered: tuple[Any, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "registered", _registered(self.registered))
        dt = self.sim.physics_dt_s
        require(self.localization.sharp_votes <= self.grid.c_max,
                f"localization.sharp_votes ({self.localization.sharp_votes}) must be <= "
                f"grid.c_max ({self.grid.c_max})")
        whole_ticks(self.sonar.period_s, dt, "sonar.period_s")
        whole_ticks(self.sim.planner_period_s, dt, "sim.planner_period_s")

    @property
    def r_obs_m(self) -> float:
        """r_obs = r_quadrotor + r_buffer (m), eq. 4.8: how far the planners keep the
        vehicle's centre from an occupied cell."""
        return self.vehicle.radius_m + self.planner.r_buffer_m

    def group(self, cls: type[G]) -> G:
        """The parameter group ``cls`` (a registered group class, e.g. ``RouteConfig`` or
        ``VehicleConfig``) of this parameter set: its defaults unless given."""
        name = group_name(cls)
        if name in _HELD:
            return getattr(self, name)
        for values in self.registered:
            if type(values) is cls:
                return values
        return cls()

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> Config:
        """Build from ``{"planner": {"mu1": 6}, …}`` (any subset; old spellings of moved
        keys accepted); unknown groups or keys are errors."""
        return cls().merged(data)

    def merged(self, data: dict[str, Any] | None, *, strict_bools: bool = False) -> Config:
        """A copy with the groups and keys of ``data`` (as ``from_dict`` takes) replaced.

        A parameter given under both its spellings is an error. With ``strict_bools``
        (files, whose formats have booleans) a boolean key takes only a boolean.
        """
        data = {} if data is None else data
        if not isinstance(data, dict):
            raise ConfigError("a config must be a mapping of groups "
                              f"({', '.join(groups())}) to mappings")
        for group in data:
            if group not in registered_groups():
                raise unknown_group(group)
        given: Assigned = {}
        for group, values in data.items():
            if not isinstance(values, dict):
                raise ConfigError(f"config group {group!r} must be a mapping of keys to "
                                  "values")
            for key, value in values.items():
                where, spelled = resolve(group, key), f"{group}.{key}"
                if where in given:
                    raise ConfigError(f"{given[where][0]} and {spelled} are one parameter "
                                      f"({'.'.join(where)}): give it once")
                given[where] = (spelled, value)
        return self._assigned(given, strict_bools)

    @classmethod
    def load(cls, path: str | Path, base: Config | None = None) -> Config:
        """Read a config file over ``base`` (default: the default parameters): TOML if
        its name ends ``.toml``, else YAML; groups of keys, any subset; booleans must be
        the format's own (``true``, not ``"yes"``). Errors name the file and the key."""
        try:
            data = load_document(path, "config file")
            return (base or cls()).merged(data, strict_bools=True)
        except InputError as exc:
            raise ConfigError(str(exc)) from None
        except ConfigError as exc:
            raise ConfigError(f"config file {path}: {exc}") from None

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Every parameter as a plain nested dict (YAML/JSON friendly): the form results
        DBs and recordings store and experiment ids hash.

        A key that moved is written under its old spelling (``schema.ALIASES``:
        ``planner.bendy_lookahead_m``, not ``bendy.lookahead_m``), and a group or key
        added later (``stored_default=False``) only when it is not at its default, so
        that a stored experiment keeps its id; ``from_dict`` reads either spelling,
        ``sonarnav config show`` prints the new one.
        """
        out: dict[str, dict[str, Any]] = {}
        for name, values in self._values().items():
            if name in UNSTORED_AT_DEFAULT and values == dataclasses.asdict(groups()[name]()):
                continue
            unstored = {f.name: f.default for f in dataclasses.fields(groups()[name])
                        if not f.metadata.get("stored_default", True)}
            for key, value in values.items():
                if key in unstored and value == unstored[key]:
                    continue                       # added later, at its default
                group, spelled = stored_spelling(name, key)
                out.setdefault(group, {})[spelled] = value
        return out

    def replace(self, *instances: Any, **named: Any) -> Config:
        """A copy with whole groups replaced: instances of any group
        (``cfg.replace(RouteConfig(replan_s=2.0))``) or layer groups by name
        (``cfg.replace(sim=SimConfig(...))``)."""
        registered = {group_name(type(values)): values for values in self.registered}
        for values in instances:
            name = group_name(type(values))
            if name in _HELD:
                named[name] = values
            else:
                registered[name] = values
        return dataclasses.replace(self, registered=tuple(registered.values()), **named)

    def with_overrides(self, assignments: Iterable[str]) -> Config:
        """A copy with ``"group.key=value"`` assignments applied in order (values parsed
        as YAML; old spellings of moved keys accepted)."""
        given: Assigned = {}
        for text in assignments:
            if "=" not in text or "." not in text.split("=", 1)[0]:
                raise ConfigError(f"override {text!r} must look like group.key=value, "
                                  "e.g. planner.mu1=6")
            dotted, raw = text.split("=", 1)
            group, key = dotted.strip().split(".", 1)
            where = resolve(group, key)
            try:
                value = load_yaml(raw, f"--set {dotted.strip()}")
            except InputError as exc:
                raise ConfigError(str(exc)) from None
            given.pop(where, None)              # the last assignment of a key counts
            given[where] = (f"{group}.{key}", value)
        return self._assigned(given, strict_bools=False)

    def _values(self) -> dict[str, dict[str, Any]]:
        """``{group: {key: value}}`` of every group, under the keys' current names."""
        return {name: dataclasses.asdict(self.group(cls)) for name, cls in groups().items()}

    def _assigned(self, given: Assigned, strict_bools: bool) -> Config:
        """A copy with the ``given`` values, coerced and checked; errors name a key as
        it was spelled."""
        values = self._values()
        for (group, key), (spelled, value) in given.items():
            f = next(f for f in fields(groups()[group]) if f.name == key)
            values[group][key] = coerce(spelled, f, value, strict_bools=strict_bools)
            if spelled != f"{group}.{key}":
                check_value(spelled, f, values[group][key])
        built = {name: cls(**values[name]) for name, cls in groups().items()}
        return Config(**{name: built.pop(name) for name in _HELD},
                      registered=tuple(built.values()))


def groups() -> dict[str, type[Any]]:
    """Every parameter group by name: those ``Config`` holds as fields, in their order,
    then the registered ones (``register_group``) by name."""
    registered = registered_groups()
    held = {name: registered[name] for name in _HELD}
    return held | {name: registered[name] for name in sorted(registered) if name not in held}


def _registered(values: Iterable[Any]) -> tuple[Any, ...]:
    """``Config.registered`` normalised: one instance per group (the last given), those
    that differ from the group's defaults, by group name."""
    by_name: dict[str, Any] = {}
    for v in values:
        name = group_name(type(v))
        require(name not in _HELD, f"{name} is a field of Config; give it as {name}=...")
        by_name[name] = v
    return tuple(by_name[n] for n in sorted(by_name) if by_name[n] != type(by_name[n])())


_HELD = tuple(f.name for f in fields(Config) if f.name != "registered")  # groups as fields


class _Groups(Mapping[str, type[Any]]):
    """``groups()`` as a read-only mapping that follows later registrations."""

    def __getitem__(self, name: str) -> type[Any]:
        return groups()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(groups())

    def __len__(self) -> int:
        return len(groups())

    def __repr__(self) -> str:
        return f"GROUPS({', '.join(groups())})"


GROUPS: Mapping[str, type[Any]] = _Groups()    # every group by name, registered ones included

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
        raise unknown("preset", name, PRESETS) from None
