"""Recorded episodes replay bit for bit (a refactoring must not change a flight).

The fingerprints in ``data/golden_episodes.json`` were written by
``tests/golden_episodes.py``; regenerate them only for a change meant to alter flights.
"""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from golden_episodes import CASES, PATH, fingerprint

GOLDEN = {(row["world"], row["planner"]): row
          for row in json.loads(PATH.read_text(encoding="utf-8"))}


@pytest.mark.parametrize(("world", "planner"), CASES)
def test_episode_replays_bit_for_bit(world, planner):
    assert fingerprint(world, planner) == GOLDEN[(world, planner)]
