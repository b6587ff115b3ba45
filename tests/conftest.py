"""Shared fixtures: a headless matplotlib backend, a tiny world and the BARN worlds; and
a check that fails the run if any test wrote outside its temporary folder."""

import os
import subprocess
from pathlib import Path

import matplotlib
import pytest
from hypothesis import settings

from sonarnav.world import barn_tasks_path

matplotlib.use("Agg")

# property tests draw the same examples on every run and machine: a CI run cannot fail
# on an example no earlier run tried (hypothesis's own random seed otherwise)
settings.register_profile("sonarnav", derandomize=True)
settings.load_profile("sonarnav")


# A 6 m room with a box in the middle: the smallest world worth a Monte Carlo run.
TINY_WORLD_YAML = """kind: demo
description: a 6 m room with a box in the middle
bounds: [0, 0, 6, 6]
resolution_m: 0.05
shapes:
  - {type: rect, min: [2.6, 2.6], max: [3.4, 3.4]}
"""


@pytest.fixture
def tiny_world_yaml() -> str:
    """Text of a small shape-world file (``TINY_WORLD_YAML``)."""
    return TINY_WORLD_YAML


@pytest.fixture
def barn_dir() -> Path:
    """The folder of the BARN worlds shipped with the package."""
    return barn_tasks_path().parent


# --------------------------------------------------------------------------- writes outside

REPO = Path(__file__).resolve().parents[1]
# what importing and compiling leaves in the tree or the home folder, not a test's output
CACHES = ("__pycache__", ".nbi", ".nbc", ".pyc", ".hypothesis", ".pytest_cache",
          ".ruff_cache", ".mypy_cache", ".import_linter_cache", ".grimp_cache", "site-packages",
          ".egg-info")
HOME_CACHES = {".cache", ".config", ".local", ".matplotlib", ".numba", ".python_history"}


def _outside_snapshot() -> set[str]:
    """Entries a test could leave outside its ``tmp_path``: top-level names of the file
    system and of the home folder, and files in the repository that git does not track."""
    found = {f"/{name}" for name in os.listdir("/")}
    home = Path.home()
    if home.is_dir():
        found |= {str(home / name) for name in os.listdir(home) if name not in HOME_CACHES}
    try:
        listing = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all",
                                  "--ignored"], cwd=REPO, capture_output=True, text=True,
                                 timeout=60, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return found                       # not a git checkout: the tree is not checked
    for line in listing.splitlines():
        if line[:2] in ("??", "!!") and not any(c in line for c in CACHES):
            found.add(str(REPO / line[3:]))
    return found


def pytest_sessionstart(session):
    session.config.stash[_BEFORE] = _outside_snapshot()


def pytest_sessionfinish(session, exitstatus):
    """Fail the run if it left anything outside the tests' temporary folders."""
    before = session.config.stash.get(_BEFORE, None)
    if before is None or hasattr(session.config, "workerinput"):
        return
    left = sorted(_outside_snapshot() - before)
    if left:
        print("\nthe tests wrote outside tmp_path (write under tmp_path instead):\n  "
              + "\n  ".join(left))
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


_BEFORE = pytest.StashKey[set]()
