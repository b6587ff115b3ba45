"""Output paths, checked before any work: a command that would fly for minutes and then
find that it cannot write its result refuses at once instead.

Each check proves the place writable without leaving anything behind: it creates and
removes a probe file in the folder the output goes to or, where that folder does not exist
yet, in its nearest existing parent (the command makes the rest when it writes). So a
read-only file system, a special folder such as ``/proc``, or a file where a folder
belongs is found in milliseconds. An existing output file is overwritten only if it is a
regular file; the messages name the option and say what is accepted.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from sonarnav.cli.common import CliError


def _writable_folder(folder: Path, option: str, text: str) -> None:
    """Refuse unless ``folder``, or its nearest existing parent if it is not there yet,
    is a folder in which a file can be made."""
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise CliError(f"{option} {text}: {existing} is not a directory")
    try:
        with tempfile.NamedTemporaryFile(dir=existing, prefix=".sonarnav-probe-"):
            pass
    except OSError as exc:
        where = folder if existing == folder else f"{folder} (in {existing})"
        raise CliError(f"{option} {text}: cannot write {where} ({exc.strerror})") from None


def output_folder(text: str, option: str) -> Path:
    """The folder ``text`` of ``option``: a folder, or a path where one can be made."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise CliError(f"{option} {text}: exists and is not a directory; {option} takes a "
                       "directory")
    _writable_folder(path, option, text)
    return path


def output_file(text: str, option: str, suffixes: tuple[str, ...] = ()) -> Path:
    """The file ``text`` of ``option``: a name ending in one of ``suffixes`` (any if
    empty), not a folder or a device, in a writable folder; not written yet."""
    path = Path(text)
    if suffixes and path.suffix.lower() not in suffixes:
        raise CliError(f"{option} {text}: the name must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise CliError(f"{option} {text}: is a directory; {option} takes a file name")
    if path.exists() and not path.is_file():
        raise CliError(f"{option} {text}: is not a regular file (a device or pipe)")
    _writable_folder(path.parent, option, text)
    if path.exists() and not os.access(path, os.W_OK):
        raise CliError(f"{option} {text}: the file exists and is read-only")
    return path
