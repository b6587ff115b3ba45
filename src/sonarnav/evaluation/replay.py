"""Flying stored Monte Carlo episodes again, e.g. to record the failed ones as MCAP files.

An episode is fixed by its world, planner, task and seed (``experiment`` module
docstring), so flying a stored row again with the experiment's parameters gives the same
flight, bit for bit; recorders watch it without changing it. Failures are therefore
recorded after the run, in this process, rather than by recording every episode in the
workers and throwing most recordings away.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.planning import make_planner
from sonarnav.recording.mcap_recorder import McapRecorder
from sonarnav.sim import Episode, Recorder, run_episode
from sonarnav.world import World, load_world

FAILURES = ("collision", "trapped", "timeout")   # outcomes a flight can be replayed for


def replay_episode(row: dict, world: World, config: Config, *,
                   recorders: Sequence[Recorder] = ()) -> Episode:
    """Fly the episode of a results-store ``row`` again in ``world`` (loaded from the
    row's ``world_source``) with ``config`` (the experiment's parameters), telling
    ``recorders``; the returned episode carries no trace."""
    start = Pose(row["start_x"], row["start_y"], row["start_yaw"])
    return run_episode(world, make_planner(row["planner"], config),
                       config, np.random.default_rng(row["seed"]), start=start,
                       goal=(row["goal_x"], row["goal_y"]), record=False,
                       recorders=recorders)


def recording_name(row: dict) -> str:
    """File name of a row's recording: ``PLANNER_TASK_rRUN_OUTCOME.mcap`` (characters
    other than letters, digits, ``-`` and ``.`` become ``_``)."""
    stem = f"{row['planner']}_{row['task_id']}_r{row['run']}_{row['outcome']}"
    return re.sub(r"[^A-Za-z0-9.-]+", "_", stem) + ".mcap"


def record_failures(rows: Sequence[dict], config: Config, folder: str | Path) -> list[Path]:
    """Record every row whose outcome is in ``FAILURES`` into ``folder``; returns the
    files written. Raises ``RuntimeError`` if a replay does not end as stored (it
    would mean the episode is not reproducible)."""
    folder = Path(folder)
    worlds: dict[str, World] = {}
    written = []
    for row in rows:
        if row["outcome"] not in FAILURES:
            continue
        source = row["world_source"]
        if source not in worlds:
            worlds[source] = load_world(source)
        world = worlds[source]
        path = folder / recording_name(row)
        recorder = McapRecorder(path, world, (row["goal_x"], row["goal_y"]), config,
                                metadata={"planner": row["planner"],
                                          "task_id": row["task_id"], "seed": str(row["seed"])})
        episode = replay_episode(row, world, config, recorders=[recorder])
        if episode.outcome != row["outcome"]:
            raise RuntimeError(f"replay of {row['planner']} on {row['task_id']} run "
                               f"{row['run']} ended {episode.outcome!r}, stored "
                               f"{row['outcome']!r}")
        written.append(path)
    return written
