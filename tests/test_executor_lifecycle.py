"""The worker processes sonarnav starts end with it, however it ends; a LocalCluster
closes without a traceback, even when the process that runs it is slow to answer."""

import importlib.util
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

psutil = pytest.importorskip("psutil")

DASK = importlib.util.find_spec("distributed") is not None
ORPHAN_DEADLINE_S = 10.0     # a poll timeout, not a measured time


def _stored(db) -> int:
    """Episodes in the results DB being written, 0 while it does not exist yet."""
    try:
        conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
        try:
            return conn.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


def _alive(processes) -> list:
    out = []
    for process in processes:
        try:
            if process.is_running() and process.status() != psutil.STATUS_ZOMBIE:
                out.append(process)
        except psutil.NoSuchProcess:
            pass
    return out


@pytest.mark.parametrize("executor, stop", [
    ("pool", signal.SIGKILL), ("pool", signal.SIGTERM),
    pytest.param("dask", signal.SIGKILL, marks=pytest.mark.skipif(
        not DASK, reason="dask[distributed] is not installed")),
    pytest.param("dask", signal.SIGTERM, marks=pytest.mark.skipif(
        not DASK, reason="dask[distributed] is not installed")),
], ids=["pool-kill", "pool-term", "dask-kill", "dask-term"])
def test_workers_end_with_their_parent(tmp_path, tiny_world_yaml, executor, stop):
    (tmp_path / "tiny.yaml").write_text(tiny_world_yaml)
    tasks = tmp_path / "tasks.csv"
    tasks.write_text("world,start_x,start_y,start_yaw,goal_x,goal_y\n"
                     "tiny.yaml,1,1,0,5,5\ntiny.yaml,1,3,0.3,5,3\n")
    db = tmp_path / "r.db"
    argv = [sys.executable, "-m", "sonarnav", "montecarlo", "--tasks", str(tasks),
            "--planners", "vfh-star", "--runs", "500", "--time-limit", "20",
            "--workers", "2", "--db", str(db), "--json"]
    if executor == "dask":
        argv += ["--dask", "local"]
    parent = subprocess.Popen(argv, cwd=tmp_path, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True)
    descendants: list = []
    try:
        tree = psutil.Process(parent.pid)
        deadline = time.monotonic() + 180
        while _stored(db) == 0:          # killed mid-run: its workers are up and flying
            assert parent.poll() is None, parent.stderr.read()
            assert time.monotonic() < deadline, "no episode stored in 180 s"
            time.sleep(0.2)
        descendants = tree.children(recursive=True)
        assert len(descendants) >= 2       # the workers (and their helpers)
        parent.send_signal(stop)
        status = parent.wait(timeout=60)
        deadline = time.monotonic() + ORPHAN_DEADLINE_S
        while _alive(descendants) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(descendants), [p.cmdline()[:4] for p in _alive(descendants)]
        if stop == signal.SIGTERM:   # stopped like Ctrl-C: closed, and says what is kept
            err = parent.stderr.read()
            assert status == 143, err
            assert "sonarnav: terminated; " in err and "--resume" in err
            assert "Traceback" not in err
            assert _stored(db) >= 1
    finally:   # whatever failed, leave nothing of ours running
        if parent.poll() is None:
            parent.kill()
        for process in _alive(descendants):
            process.kill()
        parent.wait(timeout=30)


SLOW_PARENT = """
import sys, threading, time
from sonarnav.evaluation.experiment import open_executor

def spin(stop):
    while not stop.is_set():
        sum(range(1000))

if __name__ == "__main__":
    sys.setswitchinterval(0.05)      # busy threads keep the scheduler slow to answer
    stop = threading.Event()
    with open_executor(2, dask="local") as executor:
        print(executor.submit(sum, [1, 2]).result())
        for _ in range(4):
            threading.Thread(target=spin, args=(stop,), daemon=True).start()
        time.sleep(1.5)              # heartbeats in flight when the cluster closes
        # slow through the first seconds of the close, not all of it: starved for
        # good, the client's close would pass its own 60 s timeout
        threading.Timer(5.0, stop.set).start()
"""


@pytest.mark.skipif(not DASK, reason="dask[distributed] is not installed")
def test_a_local_cluster_closes_cleanly_when_its_process_is_slow(tmp_path):
    script = tmp_path / "slow_parent.py"
    script.write_text(SLOW_PARENT)
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "3"
    assert "Traceback" not in done.stderr, done.stderr
    assert "heartbeat" not in done.stderr, done.stderr


@pytest.mark.skipif(not DASK, reason="dask[distributed] is not installed")
def _heartbeating(dask_worker) -> bool:
    return dask_worker.periodic_callbacks["heartbeat"].is_running()


def _drops_a_failed_heartbeat(dask_worker) -> bool:
    import logging
    log = logging.getLogger("distributed.worker")
    failed, other = (log.makeRecord(log.name, logging.ERROR, __file__, 0, msg, (), None)
                     for msg in ("Failed to communicate with scheduler during heartbeat.",
                                 "Compute Failed"))
    return not log.filter(failed) and bool(log.filter(other))


@pytest.mark.skipif(not DASK, reason="dask[distributed] is not installed")
def test_a_closing_cluster_stops_heartbeats_and_drops_a_cancelled_episode_traceback():
    """The workers' heartbeats stop before the cluster closes, and a worker drops the
    failed-heartbeat record should one still be in flight (the slow-process test above
    cannot make that race happen on demand). distributed's executor may raise
    FutureCancelledError inside a tornado callback for an episode that finished as an
    interrupted run closed the client (seen once in CI); tornado would log it with a
    traceback. That record is dropped while a Dask executor is open; any other callback
    error still reaches the log."""
    import logging

    from distributed.client import FutureCancelledError

    from sonarnav.evaluation.experiment import _quiet_shutdown, open_executor

    seen: list[logging.LogRecord] = []

    class Keep(logging.Handler):
        def emit(self, record):
            seen.append(record)

    log, keep = logging.getLogger("tornado.application"), Keep()
    log.addHandler(keep)
    try:
        with open_executor(1, dask="local", planners=()) as executor:
            client = executor._client
            assert all(client.run(_drops_a_failed_heartbeat).values())
            assert all(client.run(_heartbeating).values())
            _quiet_shutdown(client)            # what the close does first
            assert not any(client.run(_heartbeating).values())
            for error in (FutureCancelledError("run_episode_spec-1", "unknown"),
                          RuntimeError("a real bug")):
                try:
                    raise error
                except Exception:
                    log.error("Exception in callback %r", "cascade", exc_info=True)
    finally:
        log.removeHandler(keep)
    assert [r.exc_info[1].args for r in seen] == [("a real bug",)]
