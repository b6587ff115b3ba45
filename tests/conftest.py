"""Shared fixtures: a headless matplotlib backend and the optional shared benchmarks."""

from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

SHARED = Path(__file__).resolve().parents[2] / "shared"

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
    """The BARN benchmark folder beside the checkout; skipped where it is absent."""
    folder = SHARED / "benchmarks" / "barn"
    if not (folder / "tasks.csv").is_file():
        pytest.skip("shared/benchmarks/barn is not present beside this checkout")
    return folder
