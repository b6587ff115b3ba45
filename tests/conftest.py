"""Shared fixtures: a headless matplotlib backend, a tiny world and the BARN worlds."""

from pathlib import Path

import matplotlib
import pytest

from sonarnav.world import barn_tasks_path

matplotlib.use("Agg")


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
