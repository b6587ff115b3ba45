"""The one mechanism behind every parameter group: fields, checks, coercion, errors, registry.

* ``param``: a dataclass field with its unit, one-line meaning and accepted ``Range`` (for
  numbers) or ``choices`` (for words); ``describe`` gives the three as ``sonarnav config
  show`` prints them.
* ``check_ranges``: refuses a group whose values lie outside their range (or are not
  finite, or not whole numbers for ``int`` fields); ``require`` states a cross-field rule.
  Every message is one line naming ``group.key`` and what is accepted: a ``ConfigError``.
* ``coerce``: a value read from a file, the command line or a stored experiment, turned
  into the field's type (or refused).
* ``register_group``: a frozen dataclass becomes the parameter group of a name, wherever
  its code lives (each layer's group in this package, a planner's beside the planner);
  ``registered_groups`` lists them, ``group_name`` names one.
* ``ALIASES``: keys that moved to another group, each old spelling with its home now.
  Old spellings are read everywhere (``--set``, ``--config`` files, stored experiments);
  ``Config.to_dict`` still writes them, so stored experiments keep their ids.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

G = TypeVar("G")

# Keys that moved to a group of their own (``group.key`` then → now). The old spelling
# is accepted wherever a key is read; ``Config.to_dict``, which results DBs and
# recordings store and experiment ids hash, keeps writing it.
ALIASES: dict[str, str] = {
    "planner.vff_attraction": "vff.attraction",
    "planner.vff_repulsion": "vff.repulsion",
    "planner.bendy_lookahead_m": "bendy.lookahead_m",
    "planner.bendy_cont_ratio": "bendy.cont_ratio",
    "planner.bendy_cont_angle_deg": "bendy.cont_angle_deg",
}

_GROUPS: dict[str, type[Any]] = {}   # every parameter group by name, in registration order
_NAMES: dict[type, str] = {}


class ConfigError(ValueError):
    """A parameter set, key or value that is not accepted; the message says why."""


def require(condition: bool, message: str) -> None:
    """Raise ``ConfigError(message)`` unless ``condition`` holds (a cross-field rule)."""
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
          choices: tuple[str, ...] | None = None, stored_default: bool = True) -> Any:
    """A config field with its unit, one-line meaning and accepted range (for numbers) or
    ``choices`` (for words); ``check_ranges`` enforces them and ``sonarnav config show``
    prints all three. A key added to a group after experiments were stored takes
    ``stored_default=False``: ``Config.to_dict`` then leaves it out while it holds its
    default, so that every experiment stored before keeps its id."""
    accepted = None if isinstance(default, bool | str) else Range(lo, hi, open_lo, open_hi)
    return field(default=default, metadata={"unit": unit, "meaning": meaning,
                                            "range": accepted, "choices": choices,
                                            "stored_default": stored_default})


def describe(f: dataclasses.Field) -> dict[str, Any]:
    """``{"unit", "range", "meaning"}`` of a field as ``sonarnav config show`` prints it."""
    accepted = f.metadata.get("range")
    if accepted is None:
        choices = f.metadata.get("choices")
        accepted = " | ".join(choices) if choices else "true | false"
    return {"unit": f.metadata.get("unit", ""), "range": str(accepted),
            "meaning": f.metadata.get("meaning", "")}


def check_value(key: str, f: dataclasses.Field, value: Any) -> None:
    """Raise ``ConfigError`` naming ``key`` if ``value`` is outside the field's choices or
    range, not finite, or not a number where one is wanted."""
    accepted = f.metadata.get("range")
    choices = f.metadata.get("choices")
    if choices is not None and value not in choices:
        raise ConfigError(f"{key} must be one of {', '.join(choices)}, got {value!r}")
    if accepted is None:
        return
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{key} must be a number, got {value!r}")
    if value not in accepted:
        unit = f" {f.metadata['unit']}" if f.metadata.get("unit") else ""
        raise ConfigError(f"{key} must be a finite number in {accepted}{unit}, got {value!r}")


def check_ranges(values: Any) -> None:
    """``check_value`` for every field of the group ``values``, in field order; the error
    names ``group.key``."""
    group = group_name(type(values))
    for f in fields(values):
        check_value(f"{group}.{f.name}", f, getattr(values, f.name))


def unknown(kind: str, name: str, accepted: Iterable[str],
            similar: Iterable[str] = ()) -> ConfigError:
    """The error for an unknown ``name`` of ``kind``: the closest of ``accepted`` (or of
    ``similar``, names also read but not listed) as "did you mean", then the accepted."""
    accepted = sorted(accepted)
    close = difflib.get_close_matches(str(name), [*accepted, *similar], n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return ConfigError(f"unknown {kind} {name!r}{hint} (accepted: {', '.join(accepted)})")


def coerce(key: str, f: dataclasses.Field, value: Any, *, strict_bools: bool = False) -> Any:
    """``value`` as the type of field ``f`` (``key`` names it in errors).

    Numbers from text or integers-as-floats are converted; a boolean field takes a
    boolean, or (unless ``strict_bools``, as for files, whose formats have booleans of
    their own) one of the words true/false, yes/no, on/off, 1/0.
    """
    target = f.type if isinstance(f.type, type) else {"float": float, "int": int,
                                                      "bool": bool}.get(str(f.type), str)
    if target is bool:
        return _boolean(key, value, strict_bools)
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


def _boolean(key: str, value: Any, strict: bool) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and strict:
        raise ConfigError(f"{key} must be true or false (unquoted), got {value!r}")
    if isinstance(value, str) and value.lower() in ("true", "yes", "1", "on"):
        return True
    if isinstance(value, str) and value.lower() in ("false", "no", "0", "off"):
        return False
    raise ConfigError(f"{key} must be true or false, got {value!r}")


def register_group(name: str, *, stored_default: bool = True) -> Callable[[type[G]], type[G]]:
    """Class decorator: the frozen dataclass is the parameter group ``name``.

    Every field must be a ``param`` (unit and meaning); its ``__post_init__`` should call
    ``check_ranges(self)``. A name taken already, not a lower-case identifier, or that of
    a key's old group (``ALIASES``) with a key of the same name is refused
    (``ValueError``). A group added after experiments were stored takes
    ``stored_default=False``: ``Config.to_dict`` then leaves it out while it holds its
    defaults, so that every experiment stored before keeps its id.
    """
    def decorate(cls: type[G]) -> type[G]:
        if not (name.isidentifier() and name == name.lower()):
            raise ValueError(f"config group name {name!r} must be a lower-case identifier")
        if name in _GROUPS:
            raise ValueError(f"config group {name!r} is registered already")
        params = getattr(cls, "__dataclass_params__", None)
        if params is None or not params.frozen:
            raise ValueError(f"config group {name!r} must be a frozen dataclass")
        for f in fields(cls):  # type: ignore[arg-type]
            if "meaning" not in f.metadata or f"{name}.{f.name}" in ALIASES:
                raise ValueError(f"{name}.{f.name} must be a param(...) and no old "
                                 "spelling of another key")
        _GROUPS[name] = cls
        _NAMES[cls] = name
        if not stored_default:
            UNSTORED_AT_DEFAULT.add(name)
        return cls

    return decorate


UNSTORED_AT_DEFAULT: set[str] = set()   # groups ``to_dict`` writes only when changed


def registered_groups() -> dict[str, type[Any]]:
    """Every registered group by name, in registration order (``Config`` orders them for
    display: ``sonarnav.config.groups``)."""
    return dict(_GROUPS)


def group_name(cls: type) -> str:
    """The name ``cls`` is registered as (``ConfigError`` if it is no parameter group)."""
    try:
        return _NAMES[cls]
    except KeyError:
        raise ConfigError(f"{cls.__qualname__} is not a registered parameter group "
                          "(sonarnav.config.register_group)") from None


def resolve(group: str, key: str) -> tuple[str, str]:
    """The ``(group, key)`` of the parameter spelled ``group.key``: itself, or where an
    old spelling (``ALIASES``) moved; ``ConfigError`` if there is none."""
    moved = ALIASES.get(f"{group}.{key}")
    if moved is not None:
        new_group, new_key = moved.split(".", 1)
        if new_group not in _GROUPS:
            raise ConfigError(f"{group}.{key} is now {moved}, a group its planner's module "
                              "registers: import sonarnav.planning first")
        return new_group, new_key
    if group not in _GROUPS:
        raise unknown_group(group)
    names = [f.name for f in fields(_GROUPS[group])]
    if key not in names:
        old_keys = [s.split(".", 1)[1] for s in ALIASES if s.startswith(f"{group}.")]
        raise unknown(f"key in group {group!r}", key, names, old_keys)
    return group, key


def unknown_group(group: Any) -> ConfigError:
    """The error for a group name that is not registered (a planner's group is registered
    when its module is imported: say so for those ``ALIASES`` lead to)."""
    if group in {moved.split(".", 1)[0] for moved in ALIASES.values()}:
        return ConfigError(f"config group {group!r} is registered by its planner's module: "
                           "import sonarnav.planning first")
    return unknown("config group", group, _GROUPS)


def stored_spelling(group: str, key: str) -> tuple[str, str]:
    """The ``(group, key)`` under which ``Config.to_dict`` writes ``group.key``: its old
    spelling if it moved (``ALIASES``), else itself."""
    old = _STORED.get(f"{group}.{key}")
    return (group, key) if old is None else (old[0], old[1])


_STORED = {new: tuple(old.split(".", 1)) for old, new in ALIASES.items()}
