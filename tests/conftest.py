"""Shared fixtures: a headless matplotlib backend and the optional shared benchmarks."""

from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

SHARED = Path(__file__).resolve().parents[2] / "shared"


@pytest.fixture
def barn_dir() -> Path:
    """The BARN benchmark folder beside the checkout; skipped where it is absent."""
    folder = SHARED / "benchmarks" / "barn"
    if not (folder / "tasks.csv").is_file():
        pytest.skip("shared/benchmarks/barn is not present beside this checkout")
    return folder
