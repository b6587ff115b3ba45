import json
import re

import pytest

from sonarnav.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_worlds_json_lists_every_kind(capsys):
    status, out, _ = run(capsys, "worlds", "--json")
    assert status == 0
    worlds = {w["name"]: w for w in json.loads(out)}
    assert {"fig3-1", "long-wall", "perpendicular-wall", "course-a", "course-d"} <= set(worlds)
    assert worlds["course-b"]["kind"] == "course"
    assert worlds["long-wall"]["kind"] == "scenario"
    assert worlds["fig3-1"]["kind"] == "demo"
    for w in worlds.values():
        assert set(w) == {"name", "kind", "size_m", "start", "goal"}
        if w["kind"] == "course":
            assert 15 <= max(w["size_m"]) <= 25


def test_worlds_show_writes_a_png(capsys, tmp_path):
    out_png = tmp_path / "room.png"
    status, _, _ = run(capsys, "worlds", "--show", "room", "--out", str(out_png))
    assert status == 0 and out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fly_json_reports_the_outcome_and_writes_the_figure(capsys, tmp_path):
    status, out, _ = run(capsys, "fly", "--world", "perpendicular-wall", "--planner", "vff",
                         "--time-limit", "5", "--seed", "3", "--json", "--out", str(tmp_path))
    assert status == 0
    result = json.loads(out)
    assert {"world", "planner", "seed", "outcome", "reached", "collided", "time_s",
            "path_length_m", "steps"} <= set(result)
    assert result["world"] == "perpendicular-wall" and result["seed"] == 3
    assert result["outcome"] in {"reached", "collision", "timeout", "trapped"}
    assert result["time_s"] <= 5.0
    assert (tmp_path / "flight_perpendicular-wall_vff.png").is_file()


@pytest.mark.parametrize(("argv", "message"), [
    (["fly", "--world", "no-such-world"], "no-such-world"),
    (["fly", "--planner", "astar"], "unknown planner 'astar'"),
    (["fly", "--planner", "vfh-str"], "unknown planner 'vfh-str'; did you mean 'vfh-star'"),
    (["fly", "--world", "missing/map.yaml"], "map.yaml"),
    (["fly", "--set", "planner.mu1=1"], "mu1 > mu2 \\+ mu3"),
    (["fly", "--set", "sim.time_limit=3"], "did you mean 'time_limit_s'"),
    (["fly", "--world", "room", "--goal", "500", "0"], "goal .* outside the map"),
    (["fly", "--world", "room", "--start", "-50", "0", "0"], "start .* outside the map"),
    (["fly", "--set", "planner.mu1=["], "--set planner.mu1: invalid YAML"),
    (["fly", "--set", "planner.mu2=-1"], r"mu2 must be a finite number in \[0, "),
    (["fly", "--set", "grid.margin_m=.inf"], "finite"),
    (["fly", "--set", "grid.initial=10"], "below grid.threshold"),
    (["fly", "--time-limit", "1e308"], r"time_limit_s must be a finite number in \(0, "),
    (["fly", "--time-limit", "3000", "--set", "sim.physics_dt_s=0.001"], "ticks per episode"),
    (["report", "missing.db"], "does not exist"),
])
def test_bad_input_is_one_line_and_exit_status_2(capsys, tmp_path, argv, message):
    import re

    status, _, err = run(capsys, *argv, "--out", str(tmp_path))
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sonarnav: error:")
    assert re.search(message, lines[0])


def test_corrupt_and_invalid_maps_are_clear_errors(capsys, tmp_path):
    yaml_path = tmp_path / "bad.yaml"
    (tmp_path / "bad.pgm").write_bytes(b"not an image")
    yaml_path.write_text("image: bad.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"
                         "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    status, _, err = run(capsys, "fly", "--world", str(yaml_path), "--start", "1", "1", "0",
                         "--goal", "2", "2", "--out", str(tmp_path))
    assert status == 2 and "bad.pgm" in err and len(err.strip().splitlines()) == 1
    yaml_path.write_text("image: bad.pgm\nresolution: -0.05\norigin: [0, 0, 0]\n")
    status, _, err = run(capsys, "fly", "--world", str(yaml_path), "--out", str(tmp_path))
    assert status == 2 and "resolution" in err
    yaml_path.write_text("image: bad.pgm\nresolution: fine\norigin: [0, 0, 0]\n")
    status, _, err = run(capsys, "fly", "--world", str(yaml_path), "--out", str(tmp_path))
    assert status == 2 and "resolution" in err


def test_start_inside_an_obstacle_is_rejected(capsys, tmp_path):
    ascii_map = tmp_path / "block.txt"
    ascii_map.write_text("..........\n....##....\n....##....\n..........\n")
    status, _, err = run(capsys, "fly", "--world", str(ascii_map), "--start", "0.22", "0.1",
                         "0", "--goal", "0.45", "0.05", "--out", str(tmp_path))
    assert status == 2 and "obstacle" in err


def test_python_dash_m_runs_the_cli():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "sonarnav", "--version"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0 and done.stdout.startswith("sonarnav ")


def test_compare_flies_each_planner_on_the_same_task(capsys, tmp_path):
    status, out, _ = run(capsys, "compare", "--world", "perpendicular-wall", "--planners",
                         "vff", "vfh", "--time-limit", "4", "--json", "--out", str(tmp_path))
    assert status == 0
    result = json.loads(out)
    assert [e["planner"] for e in result["episodes"]] == ["vff", "vfh"]
    assert all(e["time_s"] <= 4.0 for e in result["episodes"])
    assert (tmp_path / "compare_perpendicular-wall_vff_vfh.png").is_file()


@pytest.mark.parametrize("world", ["fig3-1", "unstructured", "room", "three-walls",
                                   "close-quarters", "perpendicular-wall", "long-wall",
                                   "course-a", "course-b", "course-c", "course-d"])
def test_fly_completes_on_every_built_in_world(capsys, tmp_path, world):
    status, out, _ = run(capsys, "fly", "--world", world, "--time-limit", "3", "--json",
                         "--out", str(tmp_path))
    result = json.loads(out)
    assert status == 0 and result["world"] == world and result["steps"] >= 1
    assert result["outcome"] in {"timeout", "reached"} and result["time_s"] <= 3.0


def test_fly_saves_the_certainty_map(capsys, tmp_path):
    from sonarnav.mapping.certainty import CertaintyGrid

    status, _, _ = run(capsys, "fly", "--world", "room", "--time-limit", "3",
                         "--save-map", "--json", "--out", str(tmp_path))
    assert status == 0
    assert (tmp_path / "map_room_vfh-star.png").is_file()
    grid = CertaintyGrid.load_ros_map(tmp_path / "map_room_vfh-star.yaml")
    assert grid.counts.max() >= grid.threshold           # walls were seen in 3 s
    assert (grid.counts < grid.config.initial).any()     # and free space declared


def test_planners_lists_the_registry(capsys):
    status, out, _ = run(capsys, "planners", "--json")
    rows = {r["name"]: r for r in json.loads(out)}
    assert status == 0 and set(rows) == {"bendy-ruler", "vff", "vfh", "vfh-plus", "vfh-star",
        "vfh-star-global", "vfh-star-look", "rrt", "rrt-connect", "rrt-star",
        "informed-rrt-star", "dubins-rrt-star"}
    assert rows["vfh-star"]["aliases"] == ["vfh*"]
    assert rows["vfh-star"]["summary"].startswith("VFH*: the VFH+ planner whose choice comes "
                                                  "from an A* look-ahead when the straight line")
    status, out, _ = run(capsys, "planners")
    assert status == 0 and "(also vfh+)" in out
    assert re.search(r"^vfh-plus +VFH\+: the least-cost", out, re.MULTILINE)


def test_preset_then_config_file_then_set(tmp_path):
    # each layer overrides the one before: --preset, --config FILE, --set
    from sonarnav.cli import build_parser
    from sonarnav.cli.common import config_from_args

    path = tmp_path / "c.yaml"
    path.write_text("planner:\n  mu1: 7\n  brake_limit: true\n", encoding="utf-8")
    args = build_parser().parse_args(["fly", "--preset", "thesis-literal", "--config",
                                      str(path), "--set", "planner.mu1=8"])
    config = config_from_args(args)
    assert config.planner.mu1 == 8.0                        # --set over the file
    assert config.planner.brake_limit                       # the file over the preset
    assert not config.planner.slow_off_nose                 # the preset where nobody spoke
    assert not config.grid.devote_on_miss
