"""SQLite results store: one row per episode, committed as each episode finishes.

Tables (``SCHEMA_VERSION`` 1):

* ``schema_version(version)``: one row; a file of another version is refused, unchanged.
* ``experiments``: one row per experiment definition (id, seed, runs, planners, number
  of tasks, parameter set as JSON, description, creation time, sonarnav version).
* ``episodes``: ``EPISODE_COLUMNS``, primary key (experiment_id, planner, task_id, run).
  Units: times in s, lengths in m, yaw in rad. ``seed`` is the episode's own seed: the
  flight is replayed by ``sonarnav fly --seed SEED`` with the same world, start, goal and
  parameters. ``shortest_path_m`` is the shortest collision-free path for the vehicle on
  the truth map until within the goal tolerance (``tasks.FreeSpace``); ``params`` is the
  JSON of ``Config.to_dict()``; ``extra`` the JSON of the task's extra CSV columns.
* ``paths``: the flown path of recorded episodes, ``[[x, y], …]`` (m) every 0.2 s.

Every column except ``TIMING_COLUMNS`` is a deterministic function of the experiment
definition, whatever executor ran it.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import sqlite3
from datetime import UTC, datetime
from pathlib import Path

from sonarnav import __version__
from sonarnav.sim.episode import TIMING_FIELDS, EpisodeStats

SCHEMA_VERSION = 1
_SQL_TYPES = {"str": "TEXT", "float": "REAL", "int": "INTEGER"}

EPISODE_COLUMNS = (
    ("experiment_id", "TEXT NOT NULL"), ("planner", "TEXT NOT NULL"),
    ("world", "TEXT NOT NULL"), ("world_source", "TEXT NOT NULL"),
    ("task_id", "TEXT NOT NULL"), ("run", "INTEGER NOT NULL"), ("seed", "INTEGER NOT NULL"),
    ("start_x", "REAL"), ("start_y", "REAL"), ("start_yaw", "REAL"),
    ("goal_x", "REAL"), ("goal_y", "REAL"),
    ("outcome", "TEXT NOT NULL"), ("reached", "INTEGER NOT NULL"),
    ("collided", "INTEGER NOT NULL"),
    # the episode's statistics: the fields of sim.EpisodeStats (its one home)
    *((f.name, _SQL_TYPES[str(f.type)]) for f in dataclasses.fields(EpisodeStats)
      if f.name != "outcome"),
    ("shortest_path_m", "REAL"), ("message", "TEXT"),
    ("extra", "TEXT"), ("params", "TEXT"), ("wall_s", "REAL"), ("finished_utc", "TEXT"),
)
COLUMN_NAMES = tuple(name for name, _ in EPISODE_COLUMNS)
KEY_COLUMNS = ("experiment_id", "planner", "task_id", "run")
TIMING_COLUMNS = (*TIMING_FIELDS, "wall_s", "finished_utc")

_SCHEMA = f"""
CREATE TABLE schema_version (version INTEGER NOT NULL);
CREATE TABLE experiments (
    experiment_id TEXT PRIMARY KEY, created_utc TEXT NOT NULL, seed INTEGER NOT NULL,
    runs INTEGER NOT NULL, planners TEXT NOT NULL, n_tasks INTEGER NOT NULL,
    params TEXT NOT NULL, description TEXT NOT NULL, version TEXT NOT NULL);
CREATE TABLE episodes ({", ".join(f"{n} {t}" for n, t in EPISODE_COLUMNS)},
    PRIMARY KEY ({", ".join(KEY_COLUMNS)}));
CREATE TABLE paths (experiment_id TEXT NOT NULL, planner TEXT NOT NULL,
    task_id TEXT NOT NULL, run INTEGER NOT NULL, xy TEXT NOT NULL,
    PRIMARY KEY (experiment_id, planner, task_id, run));
"""


class StoreError(ValueError):
    """A results database that cannot be used (other schema version, not a results DB)."""


def check_compatible(path: str | Path) -> bool:
    """Check an existing results DB without writing to it.

    Returns False if ``path`` does not exist (a new store will be created), True if it
    is a results DB of ``SCHEMA_VERSION``; raises ``StoreError`` otherwise. The file is
    opened read-only, so it is never modified.
    """
    path = Path(path)
    if not path.exists():
        return False
    try:
        conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    except sqlite3.Error as exc:
        raise StoreError(f"results DB {path}: cannot open it ({exc})") from None
    try:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE "
                                            "type='table'")}
        if not tables:
            return True  # an empty file: SQLite treats it as an empty database
        if "schema_version" not in tables:
            raise StoreError(f"results DB {path} is an SQLite file but not a sonarnav "
                             "results DB (no schema_version table); choose another --db")
        rows = conn.execute("SELECT version FROM schema_version").fetchall()
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"results DB {path} is not an SQLite database ({exc})") from None
    finally:
        conn.close()
    version = rows[0][0] if len(rows) == 1 else None
    if version != SCHEMA_VERSION:
        raise StoreError(f"results DB {path} has schema version {version!r}; this sonarnav "
                         f"reads version {SCHEMA_VERSION}; use the sonarnav that wrote it "
                         "or another --db")
    return True


class ResultStore:
    """An open results DB. Use as a context manager, or call ``close()``.

    Parameters
    ----------
    path : str or Path
        The SQLite file; created with the current schema if it does not exist.
    create : bool
        If False, a missing file is an error (for reading reports).
    """

    def __init__(self, path: str | Path, *, create: bool = True):
        self.path = Path(path)
        exists = check_compatible(self.path)
        if not exists and not create:
            raise StoreError(f"results DB {self.path} does not exist")
        self.conn = sqlite3.connect(self.path)
        self.conn.row_factory = sqlite3.Row
        if not create and not self._tables():
            self.conn.close()
            raise StoreError(f"results DB {self.path} is empty: no experiments to report")
        if not exists or not self._tables():
            with self.conn:
                self.conn.executescript(_SCHEMA)
                self.conn.execute("INSERT INTO schema_version VALUES (?)", (SCHEMA_VERSION,))

    def _tables(self) -> set[str]:
        return {r[0] for r in self.conn.execute(
            "SELECT name FROM sqlite_master WHERE type='table'")}

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.conn.close()

    # ------------------------------------------------------------------ writing
    def register(self, experiment_id: str, *, seed: int, runs: int, planners, n_tasks: int,
                 params: dict, description: str) -> None:
        """Record an experiment definition (kept as first written if already present)
        with the sonarnav version that ran it."""
        with self.conn:
            self.conn.execute(
                "INSERT OR IGNORE INTO experiments VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (experiment_id, _now(), seed, runs, json.dumps(list(planners)), n_tasks,
                 json.dumps(params, sort_keys=True), description, __version__))

    def add(self, row: dict, path_xy: list | None = None) -> None:
        """Insert one finished episode (and its path) and commit at once."""
        values = dict(row, finished_utc=row.get("finished_utc") or _now())
        unknown = set(values) - set(COLUMN_NAMES)
        if unknown:
            raise StoreError(f"unknown episode column(s): {', '.join(sorted(unknown))}")
        with self.conn:
            self.conn.execute(
                f"INSERT OR REPLACE INTO episodes ({', '.join(COLUMN_NAMES)}) VALUES "
                f"({', '.join('?' * len(COLUMN_NAMES))})",
                [values.get(name) for name in COLUMN_NAMES])
            if path_xy is not None:
                self.conn.execute("INSERT OR REPLACE INTO paths VALUES (?, ?, ?, ?, ?)",
                                  [values[k] for k in KEY_COLUMNS] + [json.dumps(path_xy)])

    # ------------------------------------------------------------------ reading
    def experiments(self) -> list[dict]:
        """Every experiment, oldest first, with its episode count."""
        rows = self.conn.execute(
            "SELECT e.*, (SELECT COUNT(*) FROM episodes p WHERE p.experiment_id = "
            "e.experiment_id) AS episodes FROM experiments e ORDER BY created_utc, rowid")
        return [dict(r) for r in rows]

    def experiment(self, experiment_id: str) -> dict:
        """The stored definition of one experiment (``StoreError`` if it is not here)."""
        row = self.conn.execute("SELECT * FROM experiments WHERE experiment_id = ?",
                                (experiment_id,)).fetchone()
        if row is None:
            raise StoreError(f"results DB {self.path} has no experiment {experiment_id!r}")
        return dict(row)

    def finished(self, experiment_id: str) -> set[tuple[str, str, int]]:
        """``(planner, task_id, run)`` of every stored episode of the experiment."""
        rows = self.conn.execute("SELECT planner, task_id, run FROM episodes WHERE "
                                 "experiment_id = ?", (experiment_id,))
        return {(r[0], r[1], r[2]) for r in rows}

    def episodes(self, experiment_id: str | None = None) -> list[dict]:
        """Episode rows as dicts, ordered by planner, world, task and run."""
        query = "SELECT * FROM episodes"
        args: tuple = ()
        if experiment_id is not None:
            query += " WHERE experiment_id = ?"
            args = (experiment_id,)
        query += " ORDER BY experiment_id, planner, world, task_id, run"
        return [dict(r) for r in self.conn.execute(query, args)]

    def paths(self, experiment_id: str) -> dict[tuple[str, str, int], list]:
        """``{(planner, task_id, run): [[x, y], …]}`` of the recorded episodes."""
        rows = self.conn.execute("SELECT planner, task_id, run, xy FROM paths WHERE "
                                 "experiment_id = ?", (experiment_id,))
        return {(r[0], r[1], r[2]): json.loads(r[3]) for r in rows}

    def export_csv(self, out: str | Path, experiment_id: str | None = None) -> Path:
        """Write the episode rows (all columns) to a CSV file; returns its path."""
        out = Path(out)
        rows = self.episodes(experiment_id)
        with out.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=COLUMN_NAMES)
            writer.writeheader()
            writer.writerows(rows)
        return out


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
