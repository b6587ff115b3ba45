"""Reading untrusted text files and YAML/TOML documents, with one-line errors.

Every file sonarnav reads (map and world YAML, ASCII maps, ``--config`` files, the YAML
value of a ``--set`` assignment) goes through this module:

* ``read_text`` refuses files over ``MAX_FILE_BYTES`` and text that is not UTF-8, naming
  the file;
* ``load_yaml`` parses with PyYAML's safe loader, refusing anchors and aliases (a few
  hundred bytes of nested aliases — "billion laughs" — expand to gigabytes) and nesting
  deeper than ``MAX_YAML_DEPTH``; a syntax error becomes one line with the line and
  column. Where PyYAML has libyaml (its wheels do), the C parser reads the file: its
  event stream is checked first, then the document built (a world of 10,000 shapes in a
  few seconds, where the pure-Python parser took half a minute);
* ``load_toml`` parses TOML (``tomllib``) with the same one-line errors.

Errors are ``InputError`` (a ``ValueError``) whose message starts with the file or
argument it is about. This module imports nothing of sonarnav.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import yaml

MAX_FILE_BYTES = 16 * 1024 * 1024   # a config, map YAML or ASCII map larger than this is refused
MAX_YAML_DEPTH = 64                 # nested sequences/mappings deeper than this are refused


class InputError(ValueError):
    """A file or value that cannot be read; the message names it and says why."""


class _NoAliasLoader(yaml.SafeLoader):
    """``SafeLoader`` whose composer refuses anchors, aliases and deep nesting."""

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
            mark = event.start_mark
            raise yaml.composer.ComposerError(
                None, None, "anchors and aliases (&name, *name) are not accepted", mark)
        depth = getattr(self, "_depth", 0)
        if depth >= MAX_YAML_DEPTH:
            raise yaml.composer.ComposerError(
                None, None, f"nesting deeper than {MAX_YAML_DEPTH} levels is not accepted",
                event.start_mark)
        self._depth = depth + 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth = depth


def _check_events(text: str) -> None:
    """Refuse, from libyaml's event stream, what ``_NoAliasLoader`` refuses while
    composing: anchors, aliases, and nodes nested ``MAX_YAML_DEPTH`` deep."""
    depth = 0
    for event in yaml.parse(text, Loader=yaml.CSafeLoader):
        if isinstance(event, yaml.NodeEvent):
            if isinstance(event, yaml.AliasEvent) or event.anchor is not None:
                raise yaml.composer.ComposerError(
                    None, None, "anchors and aliases (&name, *name) are not accepted",
                    event.start_mark)  # type: ignore[arg-type]  # libyaml's Mark: the same fields
            if depth >= MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nesting deeper than {MAX_YAML_DEPTH} levels is not "
                                "accepted", event.start_mark)  # type: ignore[arg-type]
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def _parse_yaml(text: str) -> Any:
    """``text`` parsed safely: by libyaml after ``_check_events`` where it is there, else
    by ``_NoAliasLoader``."""
    if LIBYAML:
        _check_events(text)
        return yaml.load(text, Loader=yaml.CSafeLoader)
    return yaml.load(text, Loader=_NoAliasLoader)


LIBYAML = getattr(yaml, "__with_libyaml__", False)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def read_text(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of ``path``; ``what`` names the kind of file in errors
    ("config file", "map YAML", …)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise InputError(f"{path}: {what} is not a regular file (a device, pipe or "
                             "directory)")
        if size > MAX_FILE_BYTES:
            raise InputError(f"{path}: {what} is {size} bytes; at most {MAX_FILE_BYTES} "
                             "are accepted")
        with path.open("rb") as handle:       # at most one byte more than accepted, even
            data = handle.read(MAX_FILE_BYTES + 1)   # if the file grew since stat
    except OSError as exc:
        raise InputError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise InputError(f"{path}: {what} is more than {MAX_FILE_BYTES} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: {what} is not UTF-8 text (byte {exc.start})") from None


def load_yaml(text: str, where: str) -> Any:
    """Parse one YAML document (safe types only, no anchors or aliases).

    Parameters
    ----------
    text : str
        The YAML text.
    where : str
        The file or argument the text came from, the start of every error message.
    """
    try:
        return _parse_yaml(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = exc.problem or exc.context or "syntax error"
        raise InputError(f"{where}: invalid YAML{at}: {_one_line(problem)}") from None
    except yaml.YAMLError as exc:
        raise InputError(f"{where}: invalid YAML: {_one_line(str(exc))}") from None
    except RecursionError:
        raise InputError(f"{where}: invalid YAML: nested too deeply") from None
    except (ValueError, OverflowError) as exc:  # a constructor's, e.g. a 5000-digit int
        raise InputError(f"{where}: invalid YAML value: {_one_line(str(exc))}") from None


def load_toml(text: str, where: str) -> dict[str, Any]:
    """Parse a TOML document (``tomllib``); ``where`` starts every error message."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{where}: invalid TOML: {_one_line(str(exc))}") from None
    except RecursionError:
        raise InputError(f"{where}: invalid TOML: nested too deeply") from None


def load_document(path: str | Path, what: str = "file") -> Any:
    """Read ``path`` and parse it as TOML (suffix ``.toml``) or YAML (anything else)."""
    path = Path(path)
    text = read_text(path, what)
    if path.suffix.lower() == ".toml":
        return load_toml(text, str(path))
    return load_yaml(text, str(path))
