"""Write ``tests/data/golden_episodes.json``: fingerprints of short episodes.

``python tests/golden_episodes.py`` regenerates the file. Run it only when a change is
meant to alter flights (e.g. a new sonar model) and say so in the commit: the test
``test_golden.py`` holds every refactoring to the recorded episodes, bit for bit.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from sonarnav import Config, load_world, make_planner, run_episode

CASES = [(world, planner) for world in ("fig3-1", "close-quarters", "perpendicular-wall")
         for planner in ("vff", "vfh", "vfh-plus", "vfh-star")] + [
    ("fig3-1", "bendy-ruler"), ("room", "vfh-star-global")]
TIME_LIMIT_S = 25.0
SEED = 0
PATH = Path(__file__).parent / "data" / "golden_episodes.json"


def digest(*arrays) -> str:
    """SHA-256 of the arrays' bytes (float64 / int8 as stored)."""
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def fingerprint(world_name: str, planner_name: str) -> dict:
    """The outcome, statistics and array digests of one recorded episode."""
    config = Config().with_overrides([f"sim.time_limit_s={TIME_LIMIT_S}"])
    episode = run_episode(load_world(world_name), make_planner(planner_name, config),
                          config, np.random.default_rng(SEED))
    trace = episode.trace
    headings = np.array([d.decision.command.heading for d in trace.decisions])
    speeds = np.array([d.decision.command.speed for d in trace.decisions])
    ranges = np.array([r.range_m for r in trace.readings])
    return {
        "world": world_name, "planner": planner_name, "outcome": episode.outcome,
        "time_s": episode.time_s, "path_length_m": episode.path_length_m,
        "steps": episode.steps, "min_clearance_m": episode.min_clearance_m,
        "searches": episode.searches, "trapped_count": episode.trapped_count,
        "pose_digest": digest(trace.t, trace.x, trace.y, trace.yaw, trace.speed,
                              trace.altitude),
        "command_digest": digest(headings, speeds),
        "range_digest": digest(ranges),
        "grid_digest": digest(episode.grid.counts),
    }


if __name__ == "__main__":
    rows = [fingerprint(w, p) for w, p in CASES]
    PATH.write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {len(rows)} episodes to {PATH}")
