"""`sonarnav montecarlo`, `report` and `reproduce`: outputs, resume, and one-line errors
(exit 2) that leave the results DB untouched."""

import hashlib
import importlib.util
import json
import sqlite3

import pytest

from sonarnav.cli import main

FAST = ["--time-limit", "3", "--set", "sim.trapped_time_s=2"]


@pytest.fixture
def tasks_csv(tmp_path, tiny_world_yaml):
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "tiny.yaml").write_text(tiny_world_yaml)
    path = tmp_path / "tasks.csv"
    path.write_text("world,start_x,start_y,start_yaw,goal_x,goal_y,level\n"
                    "maps/tiny.yaml,1,1,0,2.5,1.2,easy\n"
                    "maps/tiny.yaml,1,3,0.3,5,3,hard\n")
    return path


def _hash(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _montecarlo(tasks_csv, db, *more):
    return main(["montecarlo", "--tasks", str(tasks_csv), "--planners", "vfh", "vfh*",
                 "--db", str(db), "--workers", "1", *FAST, *more])


def test_montecarlo_json_report_and_resume(tasks_csv, tmp_path, capsys):
    db = tmp_path / "r.db"
    assert _montecarlo(tasks_csv, db, "--json", "--runs", "2") == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["planners"]) == {"vfh", "vfh-star"}
    star = summary["planners"]["vfh-star"]
    assert star["episodes"] == 4 and star["per_world"]["tiny"]["episodes"] == 4
    for key in ("successes", "success_rate", "ci95", "collisions", "timeouts", "trapped",
                "errors"):
        assert key in star and key in star["per_world"]["tiny"]
    extra = sqlite3.connect(db).execute("SELECT DISTINCT extra FROM episodes").fetchall()
    assert sorted(json.loads(e[0])["level"] for e in extra) == ["easy", "hard"]

    before = _hash(db)  # the same experiment again without --resume: refused, untouched
    assert _montecarlo(tasks_csv, db, "--runs", "2") == 2
    assert "add --resume" in capsys.readouterr().err
    assert _hash(db) == before
    assert _montecarlo(tasks_csv, db, "--runs", "2", "--resume", "--json") == 0
    assert json.loads(capsys.readouterr().out)["planners"] == summary["planners"]

    assert main(["report", str(db), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["planners"] == summary["planners"]
    out = tmp_path / "report"
    assert main(["report", str(db), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| Course | VFH | VFH* |" in printed and "wrote" in printed
    for name in ("report.md", "summary.json", "episodes.csv", "params.yaml", "paths.png",
                 "success.png"):
        assert (out / name).stat().st_size > 0
    assert "time_limit_s: 3.0" in (out / "params.yaml").read_text()


DETERMINISTIC = ("experiment_id", "planner", "task_id", "run", "seed", "outcome", "time_s",
                 "path_length_m", "min_clearance_m", "steps")


def _rows(db) -> list[tuple]:
    conn = sqlite3.connect(db)
    try:
        return conn.execute(f"SELECT {', '.join(DETERMINISTIC)} FROM episodes ORDER BY "
                            "planner, task_id, run").fetchall()
    finally:
        conn.close()


def _sql(db, *statements) -> None:
    conn = sqlite3.connect(db)
    with conn:
        for statement, values in statements:
            conn.execute(statement, values)
    conn.close()


def test_resume_finds_the_experiment_by_its_content_not_its_path(tasks_csv, tmp_path,
                                                                 monkeypatch, capsys):
    db = tmp_path / "r.db"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "link.csv").symlink_to(tasks_csv)   # its maps are beside the target
    common = ["--planners", "vfh", "--runs", "2", "--db", str(db), "--workers", "1", *FAST,
              "--json"]
    monkeypatch.chdir(tmp_path)
    assert main(["montecarlo", "--tasks", "tasks.csv", *common]) == 0
    eid = json.loads(capsys.readouterr().out)["experiment_id"]
    full = _rows(db)
    assert len(full) == 4
    for cwd, spelling in ((tmp_path, "./tasks.csv"), (elsewhere, "../tasks.csv"),
                          (elsewhere, str(tasks_csv)), (elsewhere, "link.csv")):
        # as if the last run had been interrupted after its first two episodes
        _sql(db, ("DELETE FROM episodes WHERE run = 1", ()))
        monkeypatch.chdir(cwd)
        assert main(["montecarlo", "--tasks", spelling, *common, "--resume"]) == 0, \
            capsys.readouterr().err
        assert json.loads(capsys.readouterr().out)["experiment_id"] == eid
        assert _rows(db) == full            # continued: the same rows, once each
        assert main(["report", str(db), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["experiment_id"] == eid
        conn = sqlite3.connect(db)
        assert conn.execute("SELECT COUNT(*) FROM experiments").fetchone() == (1,)
        conn.close()


def test_resume_refuses_a_changed_map_and_continues_a_former_id(tasks_csv, tmp_path,
                                                                 tiny_world_yaml, capsys):
    from sonarnav.config import Config
    from sonarnav.evaluation.experiment import make_experiment
    from sonarnav.evaluation.tasks import read_tasks_csv

    db = tmp_path / "r.db"
    common = ["--planners", "vfh", "--runs", "2", "--db", str(db), "--workers", "1", *FAST,
              "--json"]
    assert main(["montecarlo", "--tasks", str(tasks_csv), *common]) == 0
    eid = json.loads(capsys.readouterr().out)["experiment_id"]
    full = _rows(db)

    # the same file names, another map: another experiment, which --resume refuses
    map_file = tmp_path / "maps" / "tiny.yaml"
    map_file.write_text(
        tiny_world_yaml.replace("[2.6, 2.6], max: [3.4, 3.4]", "[2.6, 3.6], max: [3.4, 4.4]"))
    before = _hash(db)
    err = _error(["montecarlo", "--tasks", str(tasks_csv), *common, "--resume"], capsys)
    assert f"holds experiment {eid} with other settings: the tasks" in err
    assert _hash(db) == before
    map_file.write_text(tiny_world_yaml)

    # a DB written when map files counted by their short name: the same experiment
    # under the id it had then, interrupted, continues under that id
    conn = sqlite3.connect(db)
    params = json.loads(conn.execute("SELECT params FROM experiments").fetchone()[0])
    conn.close()
    former = make_experiment(read_tasks_csv(tasks_csv), ["vfh"], runs=2,
                             config=Config.from_dict(params)).former_id
    assert former is not None and former != eid
    _sql(db, *((f"UPDATE {table} SET experiment_id = ?", (former,))
               for table in ("experiments", "episodes", "paths")),
         ("DELETE FROM episodes WHERE run = 1", ()))
    assert main(["montecarlo", "--tasks", str(tasks_csv), *common, "--resume"]) == 0
    assert json.loads(capsys.readouterr().out)["experiment_id"] == former
    assert _rows(db) == [(former, *row[1:]) for row in full]


def _error(argv, capsys) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sonarnav: error: ")
    return err


def test_bad_input_is_one_line_and_exit_2_with_the_db_untouched(tasks_csv, tmp_path, capsys):
    db = tmp_path / "r.db"
    assert _montecarlo(tasks_csv, db) == 0
    capsys.readouterr()
    before = _hash(db)
    common = ["--db", str(db), "--workers", "1", *FAST]
    assert "unknown planner 'vfx'" in _error(
        ["montecarlo", "--tasks", str(tasks_csv), "--planners", "vfx", *common], capsys)
    assert "unknown world 'nowhere'" in _error(
        ["montecarlo", "--worlds", "nowhere", *common], capsys)
    bad = tmp_path / "bad.csv"
    bad.write_text("world,start_x,start_y\ntiny,1,1\n")
    assert "missing column(s) start_yaw, goal_x, goal_y" in _error(
        ["montecarlo", "--tasks", str(bad), *common], capsys)
    assert "argument --runs: 0 is outside [1, 100000]" in _error(
        ["montecarlo", "--tasks", str(tasks_csv), "--runs", "0", *common], capsys)
    assert _hash(db) == before

    conn = sqlite3.connect(db)
    with conn:
        conn.execute("UPDATE schema_version SET version = 99")
    conn.close()
    before = _hash(db)
    assert "schema version 99" in _error(
        ["montecarlo", "--tasks", str(tasks_csv), "--resume", *common], capsys)
    assert "schema version 99" in _error(["report", str(db)], capsys)
    assert _hash(db) == before


def test_unreachable_dask_scheduler_is_one_line(tasks_csv, tmp_path, capsys):
    if importlib.util.find_spec("distributed") is None:
        pytest.skip("dask[distributed] is not installed")
    db = tmp_path / "r.db"
    err = _error(["montecarlo", "--tasks", str(tasks_csv), "--db", str(db), "--dask",
                  "tcp://127.0.0.1:9", *FAST], capsys)
    assert "cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'" in err
    assert not db.exists()
    assert "a remote Dask cluster has its own workers" in _error(
        ["montecarlo", "--tasks", str(tasks_csv), "--db", str(db), "--dask",
         "tcp://127.0.0.1:9", "--workers", "2"], capsys)


def test_reproduce_writes_both_presets_side_by_side(tmp_path, capsys):
    out = tmp_path / "repro"
    assert main(["reproduce", "--out", str(out), "--runs", "1", "--workers", "1",
                 "--time-limit", "1.5"]) == 0
    printed = capsys.readouterr().out
    assert ("| Course | VFH · default | VFH* · default | VFH · thesis-literal | "
            "VFH* · thesis-literal | VFH (thesis) | VFH* (thesis) |") in printed
    assert printed.split("\n")[0] in (out / "presets.md").read_text()
    for preset in ("default", "thesis-literal"):
        report = (out / preset / "report.md").read_text()
        for course in ("course-a", "course-b", "course-c", "course-d"):
            assert f"| {course} |" in report
        summary = json.loads((out / preset / "summary.json").read_text())
        assert summary["planners"]["vfh"]["episodes"] == 4
        assert (out / preset / "paths.png").exists()
    literal = (out / "thesis-literal" / "params.yaml").read_text()
    assert "devote_on_miss: false" in literal and "slow_off_nose: false" in literal
    assert (out / "results.db").exists()


def test_reproduce_one_preset(tmp_path, capsys):
    out = tmp_path / "repro"
    assert main(["reproduce", "--out", str(out), "--runs", "1", "--workers", "1",
                 "--time-limit", "1.5", "--preset", "thesis-literal", "--json"]) == 0
    presets = json.loads(capsys.readouterr().out)["presets"]
    assert list(presets) == ["thesis-literal"]
    assert presets["thesis-literal"]["planners"]["vfh-star"]["episodes"] == 4
    assert main(["reproduce", "--out", str(out), "--preset", "thesis-litteral"]) == 2
    assert "unknown preset 'thesis-litteral'" in capsys.readouterr().err
