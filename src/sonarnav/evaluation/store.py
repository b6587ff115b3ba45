"""SQLite results store: one row per episode, committed as each episode finishes.

(Over 400 lines: the schema, its checks and every fault the store survives belong to
one file format.)

Tables (``SCHEMA_VERSION`` 4):

* ``schema_version(version)``: one row. A file of version 1 (before the pose error was
  stored), 2 (before the recoveries were) or 3 (before the outcome with the time limit as
  the only end and the kind of failure were) is read as it is and upgraded in place when
  an experiment is written to it: the columns ``ADDED`` in the later versions are added,
  empty for its earlier rows. A file of another version is refused, unchanged.
* ``experiments``: one row per experiment definition (id, seed, runs, planners, number
  of tasks, parameter set as JSON, description, creation time, sonarnav version).
* ``episodes``: ``EPISODE_COLUMNS``, primary key (experiment_id, planner, task_id, run).
  Units: times in s, lengths in m, yaw in rad. ``seed`` is the episode's own seed: the
  flight is replayed by ``sonarnav fly --seed SEED`` with the same world, start, goal and
  parameters. ``time_limit_outcome`` and ``time_limit_time_s`` are the outcome and
  flight time (s) of the same episode with the time limit as its only end besides the
  goal and a collision (the BARN protocol; the episode's own unless it was "trapped");
  ``failure`` why it failed (``evaluation.failures.FAILURE_KINDS``: collision, timeout,
  stall, door, exploration, thin gap, …; empty if reached).
  ``shortest_path_m`` is the shortest collision-free path for the vehicle on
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
import os
import socket
import sqlite3
import time
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

from sonarnav import __version__
from sonarnav.evaluation.failures import FAILURE_KINDS
from sonarnav.sim.episode import OUTCOMES, TIMING_FIELDS, EpisodeStats

SCHEMA_VERSION = 4
# the episode columns each version added, for upgrading an older file in place
ADDED = {2: ("ate_rmse_m", "pose_error_final_m", "pose_error_max_m"), 3: ("recoveries",),
         4: ("time_limit_outcome", "time_limit_time_s", "failure")}
READABLE_VERSIONS = (1, 2, 3, 4)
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
    # the outcome and time with the time limit as the only end (experiment._time_limit_only)
    ("time_limit_outcome", "TEXT"), ("time_limit_time_s", "REAL"),
    # why it failed, told from the vehicle's own final map (evaluation.failures)
    ("failure", "TEXT"),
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


TABLES = ("schema_version", "experiments", "episodes", "paths")
EXPERIMENT_COLUMNS = (("experiment_id", "TEXT NOT NULL"), ("created_utc", "TEXT NOT NULL"),
                      ("seed", "INTEGER NOT NULL"), ("runs", "INTEGER NOT NULL"),
                      ("planners", "TEXT NOT NULL"), ("n_tasks", "INTEGER NOT NULL"),
                      ("params", "TEXT NOT NULL"), ("description", "TEXT NOT NULL"),
                      ("version", "TEXT NOT NULL"))
# read back, a column must hold its declared type; these must be there unless the episode
# ended in an error (what every report computes with), and these hold JSON of the type
_NEEDED = {"time_s", "path_length_m"}
_JSON = {"extra": dict, "params": dict, "planners": list}
_VALUE_TYPES = {"TEXT": (str,), "REAL": (int, float), "INTEGER": (int,)}
_TYPE_WORDS = {"TEXT": "text", "REAL": "a number", "INTEGER": "a whole number"}
_LOCKS = """CREATE TABLE IF NOT EXISTS run_locks (experiment_id TEXT PRIMARY KEY,
    host TEXT NOT NULL, pid INTEGER NOT NULL, started_utc TEXT NOT NULL)"""
BUSY_TIMEOUT_S = 30.0        # SQLite waits this long for another writer's lock ...
WRITE_RETRY_S = 600.0        # ... and a store write retries for this long in all


class StoreError(ValueError):
    """A results database that cannot be used (other schema version, not a results DB,
    locked, read-only, not a file); the message names the file and says why."""


def _explain(path: Path, exc: sqlite3.Error, doing: str) -> StoreError:
    """A one-line ``StoreError`` for an SQLite error raised while ``doing`` something."""
    text = str(exc)
    if "locked" in text or "busy" in text:
        why = (f"is locked by another process (waited {BUSY_TIMEOUT_S:g} s); try again when "
               "it has finished")
    elif "readonly" in text or "read-only" in text:
        why = "is read-only (check the file's and its folder's permissions)"
    elif "unable to open" in text:
        why = "cannot be opened (check that its folder exists and is writable)"
    elif "not a database" in text or "malformed" in text:
        why = "is not an SQLite database (or is damaged); choose another --db"
    elif "disk" in text and "full" in text:
        why = "cannot grow: the disk is full"
    else:
        why = f"failed ({text})"
    return StoreError(f"results DB {path} {why}, while {doing}")


def _check_path(path: Path) -> None:
    """Refuse a path that cannot be an SQLite file: a directory, a dangling or looping
    symbolic link, a special file."""
    if path.is_symlink() and not path.exists():
        raise StoreError(f"results DB {path} is a symbolic link that leads nowhere (a loop "
                         "or a missing target); choose another --db")
    if path.is_dir():
        raise StoreError(f"results DB {path} is a directory; give a file name, e.g. "
                         f"{path / 'results.db'}")
    if path.exists() and not path.is_file():
        raise StoreError(f"results DB {path} is not a regular file")


def check_compatible(path: str | Path) -> bool:
    """Check an existing results DB without writing to it.

    Returns False if ``path`` does not exist or is an empty file (a new store will be
    created), True if it is a results DB of one of the ``READABLE_VERSIONS``; raises
    ``StoreError`` otherwise (a directory, a looping link, another SQLite file, a partial schema, a
    locked or unreadable file). The file is opened read-only, so it is never modified.
    """
    path = Path(path)
    _check_path(path)
    if not path.exists() or path.stat().st_size == 0:
        return False
    try:
        conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True,
                               timeout=BUSY_TIMEOUT_S)
    except sqlite3.Error as exc:
        raise _explain(path, exc, "opening it") from None
    try:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE "
                                            "type='table'")}
        if not tables:
            return False  # an SQLite file with no tables: a new store
        if "schema_version" not in tables:
            raise StoreError(f"results DB {path} is an SQLite file but not a sonarnav "
                             "results DB (no schema_version table); choose another --db")
        missing = [t for t in TABLES if t not in tables]
        if missing:
            raise StoreError(f"results DB {path} has a partial schema (no table "
                             f"{', '.join(missing)}); it was not written by a complete "
                             "sonarnav run, choose another --db")
        rows = conn.execute("SELECT version FROM schema_version").fetchall()
    except sqlite3.Error as exc:
        raise _explain(path, exc, "reading its schema") from None
    finally:
        conn.close()
    version = rows[0][0] if len(rows) == 1 else None
    if version not in READABLE_VERSIONS:
        raise StoreError(f"results DB {path} has schema version {version!r}; this sonarnav "
                         f"reads versions {READABLE_VERSIONS[0]} to {SCHEMA_VERSION}; use the "
                         "sonarnav that wrote it or another --db")
    return True


class ResultStore:
    """An open results DB. Use as a context manager, or call ``close()``.

    SQLite errors become ``StoreError`` (one line naming the file). Writes wait up to
    ``BUSY_TIMEOUT_S`` for another process's lock and are retried for up to
    ``WRITE_RETRY_S`` before the store gives up.

    Parameters
    ----------
    path : str or Path
        The SQLite file; created with the current schema if it does not exist (or is
        empty). The schema is created in one ``BEGIN IMMEDIATE`` transaction, so two
        processes creating the same DB at once cannot interleave.
    create : bool
        If False, a missing or empty file is an error (for reading reports).
    """

    def __init__(self, path: str | Path, *, create: bool = True):
        self.path = Path(path)
        exists = check_compatible(self.path)
        if not exists and not create:
            if self.path.exists():
                raise StoreError(f"results DB {self.path} is empty: no experiments to report")
            raise StoreError(f"results DB {self.path} does not exist")
        try:
            self.conn = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S,
                                        isolation_level=None)
        except sqlite3.Error as exc:
            raise _explain(self.path, exc, "opening it") from None
        self.conn.row_factory = sqlite3.Row
        if create:
            try:
                self._create_schema()
            except BaseException:
                self.conn.close()
                raise

    def _create_schema(self) -> None:
        """Create the tables that are missing, atomically (a no-op on a complete DB)."""
        with self._transaction("creating its schema"):
            tables = self._tables()
            if "schema_version" not in tables:
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        self.conn.execute(statement)
                self.conn.execute("INSERT INTO schema_version VALUES (?)", (SCHEMA_VERSION,))
            self._upgrade()
            self.conn.execute(_LOCKS)

    def _upgrade(self) -> None:
        """Bring a file of an older readable version to ``SCHEMA_VERSION`` (``ADDED``)."""
        (version,) = self.conn.execute("SELECT version FROM schema_version").fetchone()
        declared = dict(EPISODE_COLUMNS)
        for newer in range(version + 1, SCHEMA_VERSION + 1):
            for name in ADDED[newer]:
                self.conn.execute(f"ALTER TABLE episodes ADD COLUMN {name} {declared[name]}")
        if version != SCHEMA_VERSION:
            self.conn.execute("UPDATE schema_version SET version = ?", (SCHEMA_VERSION,))

    def _tables(self) -> set[str]:
        return {r[0] for r in self.conn.execute(
            "SELECT name FROM sqlite_master WHERE type='table'")}

    @contextmanager
    def _transaction(self, doing: str):
        """``BEGIN IMMEDIATE`` … ``COMMIT`` (rolled back on error). Taking the write lock
        and committing are retried while another process holds the DB, for up to
        ``WRITE_RETRY_S``; SQLite errors become ``StoreError`` naming ``doing``."""
        deadline = time.monotonic() + WRITE_RETRY_S
        self._retry("BEGIN IMMEDIATE", deadline, doing)
        try:
            yield
            self._retry("COMMIT", deadline, doing)
        except BaseException as exc:
            if self.conn.in_transaction:
                self.conn.execute("ROLLBACK")
            if isinstance(exc, sqlite3.Error):
                raise _explain(self.path, exc, doing) from None
            raise

    def _retry(self, statement: str, deadline: float, doing: str) -> None:
        while True:
            try:
                self.conn.execute(statement)
                return
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) or time.monotonic() > deadline:
                    if statement == "COMMIT":
                        raise
                    raise _explain(self.path, exc, doing) from None
                time.sleep(0.5)
            except sqlite3.Error as exc:
                raise _explain(self.path, exc, doing) from None

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.conn.close()

    # ------------------------------------------------------------------ writing
    def register(self, experiment_id: str, *, seed: int, runs: int, planners, n_tasks: int,
                 params: dict, description: str) -> None:
        """Record an experiment definition with the sonarnav version that ran it.

        The experiment id covers the seed, the parameters and the tasks; an experiment
        already present and run again with more planners or runs is extended: the stored
        planner list and run count are updated to what the store will hold.
        """
        planners = list(planners)
        with self._transaction(f"registering experiment {experiment_id}"):
            row = self.conn.execute("SELECT runs, planners FROM experiments WHERE "
                                    "experiment_id = ?", (experiment_id,)).fetchone()
            if row is None:
                self.conn.execute(
                    "INSERT INTO experiments VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (experiment_id, _now(), seed, runs, json.dumps(planners), n_tasks,
                     json.dumps(params, sort_keys=True), description, __version__))
                return
            stored = json.loads(row["planners"])
            merged = stored + [p for p in planners if p not in stored]
            self.conn.execute("UPDATE experiments SET runs = ?, planners = ? WHERE "
                              "experiment_id = ?",
                              (max(row["runs"], runs), json.dumps(merged), experiment_id))

    def claim(self, experiment_id: str) -> None:
        """Mark ``experiment_id`` as being run by this process; ``StoreError`` if another
        live process on this host (or any process on another host) holds it.

        A claim left by a process that no longer exists (killed) is taken over.
        """
        host, pid = socket.gethostname(), os.getpid()
        with self._transaction(f"claiming experiment {experiment_id}"):
            row = self.conn.execute("SELECT host, pid, started_utc FROM run_locks WHERE "
                                    "experiment_id = ?", (experiment_id,)).fetchone()
            if row is not None and (row["host"], row["pid"]) != (host, pid) \
                    and _alive(row["host"], row["pid"]):
                raise StoreError(
                    f"results DB {self.path}: experiment {experiment_id} is being run by "
                    f"process {row['pid']} on {row['host']} since {row['started_utc']}; "
                    "two runs may not write one experiment, wait for it or use another --db")
            self.conn.execute("INSERT OR REPLACE INTO run_locks VALUES (?, ?, ?, ?)",
                              (experiment_id, host, pid, _now()))

    def release(self, experiment_id: str) -> None:
        """Drop this process's claim on ``experiment_id`` (see ``claim``)."""
        with self._transaction(f"releasing experiment {experiment_id}"):
            self.conn.execute("DELETE FROM run_locks WHERE experiment_id = ? AND host = ? "
                              "AND pid = ?", (experiment_id, socket.gethostname(),
                                              os.getpid()))

    def add(self, row: dict, path_xy: list | None = None) -> None:
        """Insert one finished episode (and its path) and commit at once.

        An episode already stored is an error (``StoreError``): rows are never replaced.
        """
        values = dict(row, finished_utc=row.get("finished_utc") or _now())
        unknown = set(values) - set(COLUMN_NAMES)
        if unknown:
            raise StoreError(f"unknown episode column(s): {', '.join(sorted(unknown))}")
        key = [values.get(k) for k in KEY_COLUMNS]
        with self._transaction(f"storing episode {'/'.join(map(str, key))}"):
            try:
                self.conn.execute(
                    f"INSERT INTO episodes ({', '.join(COLUMN_NAMES)}) VALUES "
                    f"({', '.join('?' * len(COLUMN_NAMES))})",
                    [values.get(name) for name in COLUMN_NAMES])
            except sqlite3.IntegrityError:
                raise StoreError(f"results DB {self.path} already holds episode "
                                 f"{'/'.join(map(str, key))}; another run is writing the "
                                 "same experiment") from None
            if path_xy is not None:
                self.conn.execute("INSERT OR REPLACE INTO paths VALUES (?, ?, ?, ?, ?)",
                                  [*key, json.dumps(path_xy)])

    # ------------------------------------------------------------------ reading
    def _checked(self, table: str, columns, row: sqlite3.Row) -> dict:
        """The row as a dict without its ``rowid``, after checking that every column
        holds what the schema declares (``StoreError`` naming DB, table, row, column)."""
        values = dict(row)
        rowid = values.pop("rowid")
        for name, declared in columns:
            value, kind = values.get(name), declared.split()[0]
            where = f"results DB {self.path}: table {table}, row {rowid}, column {name}"
            if value is None:
                if "NOT NULL" in declared or (name in _NEEDED
                                              and values.get("outcome") != "error"):
                    raise StoreError(f"{where} is empty; the DB was changed outside sonarnav")
                continue
            wrong = isinstance(value, bool) or not isinstance(value, _VALUE_TYPES[kind])
            if wrong or (name in _JSON and not isinstance(_json_or_none(value), _JSON[name])):
                what = f"JSON {_JSON[name].__name__}" if name in _JSON else _TYPE_WORDS[kind]
                raise StoreError(f"{where}: {str(value)[:40]!r} is not {what}; the DB was "
                                 "changed outside sonarnav")
        if table == "episodes":
            outcome = values["outcome"]
            if outcome not in OUTCOMES:
                raise StoreError(f"results DB {self.path}: table episodes, row {rowid}, "
                                 f"column outcome: {outcome!r} is not one of "
                                 f"{', '.join(OUTCOMES)}")
            ending = values.get("time_limit_outcome")
            if ending is not None and (ending not in OUTCOMES or ending == "trapped"):
                raise StoreError(f"results DB {self.path}: table episodes, row {rowid}, "
                                 f"column time_limit_outcome: {ending!r} is not one of "
                                 f"{', '.join(o for o in OUTCOMES if o != 'trapped')}")
            failure = values.get("failure")
            if failure is not None and failure not in FAILURE_KINDS:
                raise StoreError(f"results DB {self.path}: table episodes, row {rowid}, "
                                 f"column failure: {failure!r} is not one of "
                                 f"{', '.join(FAILURE_KINDS)}")
            if (values["reached"], values["collided"]) != (int(outcome == "reached"),
                                                           int(outcome == "collision")):
                raise StoreError(f"results DB {self.path}: table episodes, row {rowid}: "
                                 f"reached/collided {values['reached']}/{values['collided']} "
                                 f"contradict the outcome {outcome!r}")
        return values

    def experiments(self) -> list[dict]:
        """Every experiment, oldest first, with its episode count."""
        rows = self.conn.execute(
            "SELECT e.rowid, e.*, (SELECT COUNT(*) FROM episodes p WHERE p.experiment_id "
            "= e.experiment_id) AS episodes FROM experiments e ORDER BY created_utc, rowid")
        return [self._checked("experiments", EXPERIMENT_COLUMNS, r) for r in rows]

    def experiment(self, experiment_id: str) -> dict:
        """The stored definition of one experiment (``StoreError`` if it is not here)."""
        row = self.conn.execute("SELECT rowid, * FROM experiments WHERE experiment_id = ?",
                                (experiment_id,)).fetchone()
        if row is None:
            raise StoreError(f"results DB {self.path} has no experiment {experiment_id!r}")
        return self._checked("experiments", EXPERIMENT_COLUMNS, row)

    def differences(self, experiment_id: str, definition: dict) -> list[str]:
        """What differs between the stored experiment ``experiment_id`` and
        ``definition`` (keys ``seed``, ``runs``, ``planners``, ``n_tasks``, ``params``):
        one phrase per difference, parameters as ``group.key``.

        The ``description`` is not compared: it says where the tasks came from as the
        command that created the experiment spelled it (``tasks file ../t.csv``), while
        the experiment is the same whatever path leads to the same tasks (its id covers
        the tasks themselves)."""
        stored = self.experiment(experiment_id)
        stored_params = json.loads(stored["params"])
        out = []
        for key in ("seed", "runs", "n_tasks"):
            if stored[key] != definition[key]:
                out.append(f"{key} {stored[key]!r} stored, {definition[key]!r} given")
        if json.loads(stored["planners"]) != list(definition["planners"]):
            out.append(f"planners {' '.join(json.loads(stored['planners']))} stored, "
                       f"{' '.join(definition['planners'])} given")
        for group, values in definition["params"].items():
            for key, value in values.items():
                old = stored_params.get(group, {}).get(key)
                if old != value:
                    out.append(f"{group}.{key} {old!r} stored, {value!r} given")
        return out

    def finished(self, experiment_id: str) -> set[tuple[str, str, int]]:
        """``(planner, task_id, run)`` of every stored episode of the experiment."""
        rows = self.conn.execute("SELECT planner, task_id, run FROM episodes WHERE "
                                 "experiment_id = ?", (experiment_id,))
        return {(r[0], r[1], r[2]) for r in rows}

    def episodes(self, experiment_id: str | None = None) -> list[dict]:
        """Episode rows as dicts, ordered by planner, world, task and run; each checked
        against the schema as it is read back (``StoreError`` on a damaged row)."""
        query = "SELECT rowid, * FROM episodes"
        args: tuple = ()
        if experiment_id is not None:
            query += " WHERE experiment_id = ?"
            args = (experiment_id,)
        query += " ORDER BY experiment_id, planner, world, task_id, run"
        return [self._checked("episodes", EPISODE_COLUMNS, r)
                for r in self.conn.execute(query, args)]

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


def _json_or_none(text: str):
    """``text`` parsed as JSON, or None if it is not JSON."""
    try:
        return json.loads(text)
    except (ValueError, RecursionError):
        return None


def _alive(host: str, pid: int) -> bool:
    """Whether process ``pid`` of ``host`` may still be running (always True for another
    host, which cannot be asked)."""
    if host != socket.gethostname():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
