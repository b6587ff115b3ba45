"""Results store: round trip, resume keys, CSV export, refusal of foreign files unchanged."""

import csv
import hashlib
import sqlite3

import pytest

from sonarnav.evaluation.store import (
    COLUMN_NAMES,
    SCHEMA_VERSION,
    ResultStore,
    StoreError,
    check_compatible,
)


def _row(planner="vfh", task="t:1", run=0, outcome="reached", **more):
    row = {"experiment_id": "e1", "planner": planner, "world": "w", "world_source": "w",
           "task_id": task, "run": run, "seed": 123, "outcome": outcome,
           "reached": int(outcome == "reached"), "collided": int(outcome == "collision"),
           "time_s": 12.5, "path_length_m": 10.0, "shortest_path_m": 8.0}
    return row | more


def _hash(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_rows_round_trip_with_paths_and_resume_keys(tmp_path):
    with ResultStore(tmp_path / "r.db") as store:
        store.register("e1", seed=0, runs=1, planners=["vfh"], n_tasks=2, params={"a": 1},
                       description="test")
        store.add(_row(), [[0.0, 0.0], [1.0, 0.5]])
        store.add(_row(task="t:2", outcome="collision", message=None))
    with ResultStore(tmp_path / "r.db", create=False) as store:
        rows = store.episodes("e1")
        assert [(r["task_id"], r["outcome"], r["collided"]) for r in rows] == [
            ("t:1", "reached", 0), ("t:2", "collision", 1)]
        assert rows[0]["finished_utc"]  # stamped when stored
        assert store.finished("e1") == {("vfh", "t:1", 0), ("vfh", "t:2", 0)}
        assert store.finished("other") == set()
        assert store.paths("e1") == {("vfh", "t:1", 0): [[0.0, 0.0], [1.0, 0.5]]}
        (meta,) = store.experiments()
        assert (meta["experiment_id"], meta["episodes"], meta["n_tasks"]) == ("e1", 2, 2)


def test_unknown_columns_are_refused(tmp_path):
    with ResultStore(tmp_path / "r.db") as store, pytest.raises(StoreError, match="colour"):
        store.add(_row(colour="red"))


@pytest.mark.parametrize("ending", ["trapped", "lost"])
def test_a_time_limit_outcome_that_is_no_outcome_without_the_rule_is_refused(ending,
                                                                             tmp_path):
    with ResultStore(tmp_path / "r.db") as store:
        store.add(_row(time_limit_outcome=ending))
        with pytest.raises(StoreError, match="column time_limit_outcome"):
            store.episodes()


def test_csv_export_has_every_column(tmp_path):
    with ResultStore(tmp_path / "r.db") as store:
        store.add(_row())
        store.add(_row(planner="vfh-star"))
        out = store.export_csv(tmp_path / "e.csv")
    with out.open() as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == COLUMN_NAMES
    assert [r["planner"] for r in rows] == ["vfh", "vfh-star"]
    assert rows[0]["path_length_m"] == "10.0"


def test_other_schema_version_is_refused_and_left_unchanged(tmp_path):
    path = tmp_path / "old.db"
    with ResultStore(path) as store:
        store.add(_row())
    conn = sqlite3.connect(path)
    with conn:
        conn.execute("UPDATE schema_version SET version = ?", (SCHEMA_VERSION + 1,))
    conn.close()
    before = _hash(path)
    with pytest.raises(StoreError, match=f"schema version {SCHEMA_VERSION + 1}"):
        ResultStore(path)
    assert _hash(path) == before


def test_foreign_files_are_refused_and_left_unchanged(tmp_path):
    other = tmp_path / "other.db"
    conn = sqlite3.connect(other)
    with conn:
        conn.execute("CREATE TABLE things (x)")
    conn.close()
    text = tmp_path / "notes.db"
    text.write_text("not a database, just text " * 10)
    for path, pattern in ((other, "not a sonarnav results DB"), (text, "not an SQLite")):
        before = _hash(path)
        with pytest.raises(StoreError, match=pattern):
            check_compatible(path)
        assert _hash(path) == before


def test_missing_db_is_not_created_when_reading(tmp_path):
    path = tmp_path / "absent.db"
    assert check_compatible(path) is False
    with pytest.raises(StoreError, match="does not exist"):
        ResultStore(path, create=False)
    assert not path.exists()


@pytest.mark.parametrize("version", [1, 2, 3])
def test_an_older_file_is_read_as_it_is_and_upgraded_when_written(version, tmp_path):
    """Version 1 had no pose error, version 2 no recoveries, version 3 no outcome with
    the time limit as the only end."""
    from sonarnav.evaluation.store import ADDED

    path = tmp_path / f"v{version}.db"
    with ResultStore(path) as store:
        store.add(_row())
    conn = sqlite3.connect(path)          # the file as that version wrote it
    dropped = [name for newer in range(version + 1, SCHEMA_VERSION + 1)
               for name in ADDED[newer]]
    with conn:
        for name in dropped:
            conn.execute(f"ALTER TABLE episodes DROP COLUMN {name}")
        conn.execute("UPDATE schema_version SET version = ?", (version,))
    conn.close()
    before = _hash(path)
    with ResultStore(path, create=False) as store:
        (old,) = store.episodes()
    assert old["time_s"] == 12.5 and not set(dropped) & set(old)
    assert _hash(path) == before                         # reading changes nothing
    with ResultStore(path) as store:
        store.add(_row(run=1, ate_rmse_m=0.25, recoveries=2, time_limit_outcome="reached",
                       time_limit_time_s=12.5))
        rows = {r["run"]: r for r in store.episodes()}
    assert all(rows[0][name] is None for name in dropped)
    assert rows[1]["ate_rmse_m"] == 0.25 and rows[1]["recoveries"] == 2
    assert rows[1]["time_limit_outcome"] == "reached"
    conn = sqlite3.connect(path)
    assert conn.execute("SELECT version FROM schema_version").fetchone() == (SCHEMA_VERSION,)
    conn.close()
