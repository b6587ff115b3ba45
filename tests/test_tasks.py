"""Tasks: CSV parsing and its errors, truth-map free space and shortest paths, sampling."""

import math
from pathlib import Path

import numpy as np
import pytest

from sonarnav.config import Config
from sonarnav.evaluation.tasks import (
    BENCHMARKS,
    FreeSpace,
    TaskError,
    read_tasks_csv,
    sample_tasks,
    world_label,
)
from sonarnav.geometry import GridGeometry
from sonarnav.world import World

HEADER = "world,start_x,start_y,start_yaw,goal_x,goal_y"


def _world(occupied_boxes=(), size=6.0, res=0.05, name="box"):
    """A ``size`` x ``size`` m world with the given boxes ``(x0, y0, x1, y1)`` (m) solid."""
    geometry = GridGeometry.covering(0, 0, size, size, res)
    iy, ix = np.mgrid[0:geometry.height, 0:geometry.width]
    x, y = geometry.cell_to_world(ix, iy)
    occupied = np.zeros(geometry.shape, bool)
    for x0, y0, x1, y1 in occupied_boxes:
        occupied |= (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    return World(occupied, geometry, name=name)


def test_world_label_of_names_and_paths():
    assert world_label("course-a") == "course-a"
    assert world_label("/data/barn/world_12.yaml") == "world_12"
    assert world_label("maps/room.txt") == "room"


# --------------------------------------------------------------------------- CSV

def test_csv_reads_tasks_and_keeps_extra_columns(tmp_path):
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "m.yaml").write_text("x")
    path = tmp_path / "t.csv"
    path.write_text(f"{HEADER},difficulty,note\n"
                    "course-a,1,2,1.5707963,5,6,3,easy\n"
                    "maps/m.yaml,1.5,2.5,-3.0,5.5,6.5,0.25,x\n")
    first, second = read_tasks_csv(path)
    assert first.world == "course-a" and first.label == "course-a"
    assert (first.start.x, first.start.y) == (1.0, 2.0)
    assert first.start.yaw == pytest.approx(1.5707963)
    assert first.goal == (5.0, 6.0)
    assert first.extra == {"difficulty": 3, "note": "easy"}
    assert second.world == str((tmp_path / "maps" / "m.yaml").resolve())
    assert second.label == "m" and second.extra == {"difficulty": 0.25, "note": "x"}
    assert (first.task_id, second.task_id) == ("course-a:1", "m:2")


def test_csv_task_id_column_names_tasks(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text(f"task_id,{HEADER}\nalpha,course-a,1,1,0,5,5\n")
    (task,) = read_tasks_csv(path)
    assert task.task_id == "alpha" and task.extra == {}


def test_csv_missing_columns_names_file_and_columns(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("world,start_x,start_y,goal_x\ncourse-a,1,1,5\n")
    with pytest.raises(TaskError, match=r"bad\.csv: missing column\(s\) start_yaw, goal_y"):
        read_tasks_csv(path)


@pytest.mark.parametrize(("line", "pattern"), [
    ("course-a,1,1,0,5,abc", r"row 2 \(line 3\), column goal_y: 'abc' is not a finite"),
    ("course-a,1,1,nan,5,5", r"row 2 \(line 3\), column start_yaw"),
    ("course-a,1,1,0,5", r"row 2 \(line 3\): expected 6 fields"),
    ("course-a,1,1,0,5,5,9", r"row 2 \(line 3\): expected 6 fields"),
    (",1,1,0,5,5", r"row 2 \(line 3\), column world: empty"),
])
def test_csv_unreadable_rows_name_row_and_column(tmp_path, line, pattern):
    path = tmp_path / "t.csv"
    path.write_text(f"{HEADER}\ncourse-a,1,1,0,5,5\n{line}\n")
    with pytest.raises(TaskError, match=pattern):
        read_tasks_csv(path)


def test_csv_duplicate_ids_empty_and_missing_files(tmp_path):
    dup = tmp_path / "dup.csv"
    dup.write_text(f"task_id,{HEADER}\na,course-a,1,1,0,5,5\na,course-a,2,2,0,5,5\n")
    with pytest.raises(TaskError, match="'a' repeats row 1"):
        read_tasks_csv(dup)
    empty = tmp_path / "empty.csv"
    empty.write_text(HEADER + "\n")
    with pytest.raises(TaskError, match="no task rows"):
        read_tasks_csv(empty)
    with pytest.raises(TaskError, match="cannot read tasks file"):
        read_tasks_csv(tmp_path / "absent.csv")


def test_barn_tasks_parse_as_is(barn_dir):
    tasks = read_tasks_csv(barn_dir / "tasks.csv")
    assert len(tasks) == 50
    first = tasks[0]
    assert first.label == "barn-0"
    assert first.start.xy == (-2.25, 3.0) and first.goal == (-2.25, 13.0)
    assert first.start.yaw == pytest.approx(math.pi / 2, abs=1e-6)
    assert set(first.extra) == {"optimal_path_m", "cylinders"}
    assert [t.world for t in tasks] == [f"barn-{6 * i}" for i in range(50)]   # built-ins
    assert all((barn_dir / f"world_{6 * i}.yaml").is_file() for i in range(50))


def test_the_barn_benchmark_is_its_tasks_and_rules():
    barn = BENCHMARKS["barn"]
    assert (barn.goal_tolerance_m, barn.time_limit_s) == (1.0, 100.0)
    assert len(read_tasks_csv(barn.tasks)) == 50


# --------------------------------------------------------------------------- free space

def test_shortest_path_in_an_empty_world_is_the_straight_line():
    free = FreeSpace(_world(), radius_m=0.27, resolution_m=0.1)
    # cell centres: straight along a row, and ten knight moves (2, 1) cells
    assert free.shortest_path_m((1.05, 1.05), (4.95, 1.05)) == pytest.approx(3.9)
    assert free.shortest_path_m((1.05, 1.05), (3.05, 2.05)) == pytest.approx(math.sqrt(5))
    # ending on the goal circle: 1 m tolerance shortens it by 1 m (to within a cell)
    assert free.shortest_path_m((1.05, 1.05), (4.95, 1.05), 1.0) == pytest.approx(2.9,
                                                                                 abs=0.1)


def test_free_space_respects_the_vehicle_radius():
    # a wall across x = 3 with a gap of 0.4 m (narrower than the 0.54 m vehicle) ...
    narrow = FreeSpace(_world([(2.9, 0, 3.1, 2.8), (2.9, 3.2, 3.1, 6)]), radius_m=0.27)
    assert not narrow.connected((1, 3), (5, 3))
    assert narrow.shortest_path_m((1, 3), (5, 3)) == math.inf
    # ... and of 1.2 m: passable, the path goes through the gap
    wide = FreeSpace(_world([(2.9, 0, 3.1, 2.4), (2.9, 3.6, 3.1, 6)]), radius_m=0.27)
    assert wide.connected((1, 3), (5, 3))
    assert wide.shortest_path_m((1, 3), (5, 3)) == pytest.approx(4.0, abs=0.15)
    assert wide.shortest_path_m((1, 1), (5, 1)) > 4.0 + 1.0  # detour via y ≈ 3
    assert not wide.connected((0.1, 3), (5, 3))  # start against the map border


# --------------------------------------------------------------------------- sampling

def test_sampled_tasks_are_deterministic_free_far_apart_and_connected():
    world = _world([(2.9, 0, 3.1, 2.4), (2.9, 3.6, 3.1, 6), (1, 4, 2, 5)])
    config = Config()
    free = FreeSpace(world, config.vehicle.radius_m)
    first = sample_tasks(world, 10, np.random.default_rng(7), config, free=free)
    again = sample_tasks(world, 10, np.random.default_rng(7), config, free=free)
    other = sample_tasks(world, 10, np.random.default_rng(8), config, free=free)
    assert first == again and first != other
    r_min = config.vehicle.radius_m + config.planner.r_buffer_m + 0.2
    for task in first:
        assert world.clearance(*task.start.xy) >= r_min - 1e-9
        assert world.clearance(*task.goal) >= r_min - 1e-9
        assert task.start.distance_to(task.goal) >= 3.0  # half the 6 m side
        assert free.connected(task.start.xy, task.goal)
        tenths = math.degrees(task.start.yaw) * 10
        assert tenths == pytest.approx(round(tenths), abs=1e-6)
    assert [t.task_id for t in first[:2]] == ["box#000", "box#001"]


def test_sampling_stays_in_the_start_component_and_reports_impossible_requests():
    # a solid wall splits the world in two 3 m halves: every pair stays on one side
    world = _world([(2.9, 0, 3.1, 6)], name="split")
    config = Config()
    tasks = sample_tasks(world, 8, np.random.default_rng(1), config, min_separation_m=1.5)
    for task in tasks:
        assert (task.start.x < 3) == (task.goal[0] < 3)
    with pytest.raises(TaskError, match=r"no start/goal pair at least 5\.0 m apart"):
        sample_tasks(world, 1, np.random.default_rng(1), config, min_separation_m=5.0,
                     max_attempts=20)
    with pytest.raises(TaskError, match=">= 1"):
        sample_tasks(world, 0, np.random.default_rng(1), config)


@pytest.mark.parametrize("make", ["device", "fifo", "directory"])
def test_a_tasks_file_that_is_not_a_regular_file_is_refused_unread(make, tmp_path):
    """A device or an endless stream would otherwise be read until memory runs out."""
    import os

    path = tmp_path / "tasks.csv"
    if make == "device":
        path = Path("/dev/zero")
    elif make == "fifo":
        os.mkfifo(path)               # nothing writes: reading it would block for ever
    else:
        path.mkdir()
    with pytest.raises(TaskError, match="tasks file is not a regular file"):
        read_tasks_csv(path)


def test_a_tasks_file_over_the_size_limit_is_refused(tmp_path, monkeypatch):
    from sonarnav import safeload

    monkeypatch.setattr(safeload, "MAX_FILE_BYTES", 100)
    path = tmp_path / "tasks.csv"
    path.write_text("world,start_x,start_y,start_yaw,goal_x,goal_y\n" + "room,1,1,0,5,5\n" * 9)
    with pytest.raises(TaskError, match="tasks file is 181 bytes; at most 100 are accepted"):
        read_tasks_csv(path)
