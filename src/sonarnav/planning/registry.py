"""Planners by name: ``@register("name")`` on a class built from a ``Config``.

``make_planner("vfh*", config)`` builds one (aliases accepted); ``planner_names()`` lists
the canonical names. Registering a name or alias twice is an error, so two planners can
never silently shadow each other.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from sonarnav.config import Config
from sonarnav.config.schema import unknown
from sonarnav.planning.base import Planner

T = TypeVar("T")
_FACTORIES: dict[str, Callable[[Config], Planner]] = {}
_ALIASES: dict[str, str] = {}


def register(name: str, *, aliases: tuple[str, ...] = ()) -> Callable[[T], T]:
    """Class decorator: make the planner class available as ``name`` (and ``aliases``).

    The class is called with a ``Config`` and must follow ``planning.base.Planner``; its
    ``name`` attribute is set to ``name``. Raises ``ValueError`` for a name or alias
    that is taken.
    """
    def decorate(cls: T) -> T:
        for key in (name, *aliases):
            if key != key.lower() or not key:
                raise ValueError(f"planner name {key!r} must be non-empty lower case")
            if key in _FACTORIES or key in _ALIASES:
                raise ValueError(f"planner name {key!r} is registered already")
        _FACTORIES[name] = cls  # type: ignore[assignment]
        _ALIASES.update(dict.fromkeys(aliases, name))
        cls.name = name  # type: ignore[attr-defined]
        return cls

    return decorate


def unregister(name: str) -> None:
    """Remove ``name`` and its aliases (for tests and plug-in reloading)."""
    _FACTORIES.pop(name, None)
    for alias in [a for a, target in _ALIASES.items() if target == name]:
        del _ALIASES[alias]


def canonical_name(name: str) -> str:
    """The registered name that ``name`` (any case, or an alias) stands for; an unknown
    name is a ``ValueError`` with the closest registered name as "did you mean"."""
    key = _ALIASES.get(name.lower(), name.lower())
    if key not in _FACTORIES:
        raise unknown("planner", name, [*_FACTORIES, *_ALIASES])
    return key


def planner_names() -> list[str]:
    """Canonical names of the registered planners, sorted."""
    return sorted(_FACTORIES)


def planner_aliases(name: str) -> list[str]:
    """The aliases registered for the planner ``name`` (canonical), sorted."""
    return sorted(alias for alias, target in _ALIASES.items() if target == name)


def planner_summary(name: str) -> str:
    """The first paragraph of the registered planner class's docstring, on one line ('' if
    it has none)."""
    doc = (_FACTORIES[canonical_name(name)].__doc__ or "").strip()
    return " ".join(doc.split("\n\n")[0].split())


def make_planner(name: str, config: Config) -> Planner:
    """Build the planner called ``name`` (aliases such as ``vfh+`` and ``vfh*`` accepted)."""
    return _FACTORIES[canonical_name(name)](config)
