"""The results store under faults: locked, read-only, directory, looping link, partial
schema, empty file; resume with other settings; two writers; an empty or partial report;
episode errors that make `montecarlo` fail; workers that end with their parent."""

import json
import os
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from sonarnav import planning
from sonarnav.cli import main
from sonarnav.evaluation import store as store_module
from sonarnav.evaluation.store import ResultStore, StoreError, check_compatible

FAST = ["--time-limit", "2", "--set", "sim.trapped_time_s=2"]


@pytest.fixture
def tasks_csv(tmp_path, tiny_world_yaml):
    (tmp_path / "tiny.yaml").write_text(tiny_world_yaml)
    path = tmp_path / "tasks.csv"
    path.write_text("world,start_x,start_y,start_yaw,goal_x,goal_y\ntiny.yaml,1,1,0,2.5,1.2\n")
    return path


def montecarlo(tasks_csv, db, *more):
    return main(["montecarlo", "--tasks", str(tasks_csv), "--planners", "vfh", "--db",
                 str(db), "--workers", "1", *FAST, *more])


def last_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert err and err[-1].startswith("sonarnav: error: ")
    return err[-1]


# ----------------------------------------------------------------- the DB file itself

def test_an_empty_file_is_a_valid_new_db(tasks_csv, tmp_path, capsys):
    db = tmp_path / "empty.db"
    db.touch()
    assert check_compatible(db) is False
    assert montecarlo(tasks_csv, db, "--json") == 0
    assert json.loads(capsys.readouterr().out)["planners"]["vfh"]["episodes"] == 1


@pytest.mark.parametrize(("make", "message"), [
    ("directory", "is a directory"),
    ("loop", "symbolic link that leads nowhere"),
    ("partial", "partial schema (no table episodes, paths)"),
    ("foreign", "not a sonarnav results DB"),
    ("garbage", "is not an SQLite database"),
])
def test_unusable_db_files_are_refused_in_one_line(make, message, tasks_csv, tmp_path,
                                                   capsys):
    db = tmp_path / "r.db"
    if make == "directory":
        db.mkdir()
    elif make == "loop":
        db.symlink_to(tmp_path / "other.db")
        (tmp_path / "other.db").symlink_to(db)
    elif make in ("partial", "foreign"):
        with sqlite3.connect(db) as conn:
            conn.execute("CREATE TABLE schema_version (version INTEGER)" if make == "partial"
                         else "CREATE TABLE t (x)")
            conn.execute("CREATE TABLE experiments (x)" if make == "partial"
                         else "CREATE TABLE u (x)")
            if make == "partial":
                conn.execute("INSERT INTO schema_version VALUES (1)")
    else:
        db.write_bytes(b"not a database at all, just text" * 10)
    assert montecarlo(tasks_csv, db) == 2
    assert message in last_error(capsys)
    assert main(["report", str(db)]) == 2
    assert message in last_error(capsys)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes read-only files")
def test_a_read_only_db_is_refused_before_running(tasks_csv, tmp_path, capsys):
    db = tmp_path / "r.db"
    assert montecarlo(tasks_csv, db) == 0
    db.chmod(0o444)
    try:
        assert montecarlo(tasks_csv, db, "--seed", "3") == 2
        assert "is read-only" in last_error(capsys)
    finally:
        db.chmod(0o644)


def test_a_read_only_db_is_explained(tmp_path):
    """(Also as root:) SQLite's read-only error becomes one line naming the file."""
    db = tmp_path / "r.db"
    ResultStore(db).close()
    with sqlite3.connect(f"{db.as_uri()}?mode=ro", uri=True) as conn, \
            pytest.raises(sqlite3.OperationalError) as caught:
        conn.execute("INSERT INTO schema_version VALUES (2)")
    error = store_module._explain(db, caught.value, "storing an episode")
    assert str(error) == (f"results DB {db} is read-only (check the file's and its "
                          "folder's permissions), while storing an episode")


def test_a_db_locked_for_a_while_waits_and_keeps_every_episode(tmp_path, monkeypatch):
    monkeypatch.setattr(store_module, "WRITE_RETRY_S", 20.0)
    db = tmp_path / "r.db"
    with ResultStore(db) as store:
        blocker = sqlite3.connect(db, isolation_level=None, check_same_thread=False)
        blocker.execute("BEGIN EXCLUSIVE")
        threading.Timer(1.5, lambda: blocker.execute("COMMIT")).start()
        started = time.monotonic()
        store.conn.execute("PRAGMA busy_timeout = 200")
        store.add({"experiment_id": "e", "planner": "p", "world": "w", "world_source": "w",
                   "task_id": "t", "run": 0, "seed": 1, "outcome": "reached", "reached": 1,
                   "collided": 0})
        assert time.monotonic() - started >= 1.0
        assert store.finished("e") == {("p", "t", 0)}
        blocker.close()


def test_a_db_locked_too_long_fails_loudly_naming_the_lock(tmp_path, monkeypatch):
    monkeypatch.setattr(store_module, "WRITE_RETRY_S", 0.5)
    db = tmp_path / "r.db"
    with ResultStore(db) as store:
        store.conn.execute("PRAGMA busy_timeout = 100")
        blocker = sqlite3.connect(db, isolation_level=None)
        blocker.execute("BEGIN EXCLUSIVE")
        with pytest.raises(StoreError, match=r"is locked by another process.*while storing "
                                             r"episode e/p/t/0"):
            store.add({"experiment_id": "e", "planner": "p", "world": "w",
                       "world_source": "w", "task_id": "t", "run": 0, "seed": 1,
                       "outcome": "reached", "reached": 1, "collided": 0})
        blocker.execute("ROLLBACK")
        blocker.close()


def test_schema_creation_is_atomic_between_processes(tmp_path):
    db = tmp_path / "race.db"
    script = f"from sonarnav.evaluation.store import ResultStore\nResultStore({str(db)!r}).close()"
    procs = [subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE)
             for _ in range(4)]
    errors = [p.communicate()[1].decode() for p in procs]
    assert all(p.returncode == 0 for p in procs), errors
    with sqlite3.connect(db) as conn:
        assert conn.execute("SELECT COUNT(*) FROM schema_version").fetchone() == (1,)


# ----------------------------------------------------------------- runs and resume

@pytest.mark.parametrize(("change", "differs"), [
    (["--set", "planner.mu1=6"], "planner.mu1 5.0 stored, 6.0 given"),
    (["--seed", "4"], "seed 0 stored, 4 given"),
    (["--time-limit", "1"], "sim.time_limit_s 2.0 stored, 1.0 given"),
    (["--runs", "2"], "runs 1 stored, 2 given"),
    (["--planners", "vfh", "vff"], "planners vfh stored, vfh vff given"),
])
def test_resume_with_other_settings_is_refused_naming_what_differs(change, differs, tasks_csv,
                                                                   tmp_path, capsys):
    db = tmp_path / "r.db"
    assert montecarlo(tasks_csv, db) == 0
    capsys.readouterr()
    before = db.read_bytes()
    assert montecarlo(tasks_csv, db, "--resume", *change) == 2
    err = last_error(capsys)
    assert "--resume" in err and differs in err
    assert db.read_bytes() == before


def test_a_second_writer_of_the_same_experiment_is_refused(tmp_path):
    db = tmp_path / "r.db"
    child = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import time
        from sonarnav.evaluation.store import ResultStore
        with ResultStore({str(db)!r}) as store:
            store.claim("e1")
            print("claimed", flush=True)
            time.sleep(60)
        """)], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout is not None and child.stdout.readline().strip() == "claimed"
        with ResultStore(db) as store, pytest.raises(
                StoreError, match=rf"experiment e1 is being run by process {child.pid}"):
            store.claim("e1")
        child.kill()
        child.wait()
        with ResultStore(db) as store:   # the killed run's claim is taken over
            store.claim("e1")
            store.release("e1")
    finally:
        child.kill()
        child.wait()


def test_an_episode_stored_twice_is_refused(tmp_path):
    row = {"experiment_id": "e", "planner": "p", "world": "w", "world_source": "w",
           "task_id": "t", "run": 0, "seed": 1, "outcome": "reached", "reached": 1,
           "collided": 0, "time_s": 3.0, "path_length_m": 2.0}
    with ResultStore(tmp_path / "r.db") as store:
        store.add(row)
        with pytest.raises(StoreError, match="already holds episode e/p/t/0"):
            store.add(row | {"outcome": "collision"})
        assert store.episodes()[0]["outcome"] == "reached"


class _Boom:
    name = "boom"

    def __init__(self, config):
        self.config = config

    def reset(self, rng):
        pass

    def decide(self, observation):
        raise RuntimeError("histogram exploded")


def test_episode_errors_make_montecarlo_fail_and_say_why(tasks_csv, tmp_path, capsys):
    planning.register("boom")(_Boom)
    try:
        status = main(["montecarlo", "--tasks", str(tasks_csv), "--planners", "boom",
                       "--db", str(tmp_path / "r.db"), "--workers", "1", *FAST])
    finally:
        planning.unregister("boom")
    assert status == 1
    err = last_error(capsys)
    assert "1 of 1 episodes ended in an error" in err
    assert "RuntimeError: histogram exploded" in err


def test_report_on_an_experiment_with_no_episodes_explains_itself(tmp_path, capsys):
    db = tmp_path / "r.db"
    with ResultStore(db) as store:
        store.register("e1", seed=0, runs=1, planners=["vfh"], n_tasks=4, params={},
                       description="killed before the first row")
    assert main(["report", str(db)]) == 2
    assert "experiment e1 has no episodes yet (0 of 4 stored)" in last_error(capsys)


def test_report_on_a_partial_experiment_says_so(tasks_csv, tmp_path, capsys):
    db = tmp_path / "r.db"
    assert montecarlo(tasks_csv, db) == 0
    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE experiments SET n_tasks = 3")
    capsys.readouterr()
    assert main(["report", str(db)]) == 0
    assert "is partial, 1 of 3 episodes stored" in capsys.readouterr().err


def test_report_writes_the_config_to_rerun_the_experiment(tasks_csv, tmp_path, capsys):
    db = tmp_path / "r.db"
    assert montecarlo(tasks_csv, db, "--set", "planner.mu1=6", "--json") == 0
    first = json.loads(capsys.readouterr().out)
    for name in ("params.toml", "params.yaml"):
        assert main(["report", str(db), "--config-out", str(tmp_path / name)]) == 0
        capsys.readouterr()
        again = tmp_path / f"again-{name}.db"
        assert main(["montecarlo", "--tasks", str(tasks_csv), "--planners", "vfh", "--db",
                     str(again), "--workers", "1", "--config", str(tmp_path / name),
                     "--json"]) == 0
        rerun = json.loads(capsys.readouterr().out)
        assert rerun["experiment_id"] == first["experiment_id"]


# ----------------------------------------------------------------- workers

@pytest.mark.parametrize(("table", "change", "says"), [
    ("episodes", "time_s = 'fast'", "row 1, column time_s: 'fast' is not a number"),
    ("episodes", "time_s = NULL", "row 1, column time_s is empty"),
    ("episodes", "steps = 2.5", "row 1, column steps: '2.5' is not a whole number"),
    ("episodes", "outcome = 'crashed'", "row 1, column outcome: 'crashed' is not one of "
                                        "reached, collision"),
    ("episodes", "reached = 1 - reached", "row 1: reached/collided 0/0 contradict the "
                                          "outcome"),
    ("episodes", "extra = '{not json'", "row 1, column extra: '{not json' is not JSON dict"),
    ("experiments", "params = '[1, 2]'", "row 1, column params: '[1, 2]' is not JSON dict"),
    ("experiments", "runs = 'many'", "row 1, column runs: 'many' is not a whole number"),
])
def test_damaged_rows_are_reported_with_db_table_row_and_column(table, change, says,
                                                                 tasks_csv, tmp_path, capsys):
    db = tmp_path / "r.db"
    assert montecarlo(tasks_csv, db) == 0
    with sqlite3.connect(db) as conn:
        conn.execute(f"UPDATE {table} SET {change}")
    capsys.readouterr()
    assert main(["report", str(db)]) == 2
    error = last_error(capsys)
    assert f"results DB {db}: table {table}, {says}" in error, error
