"""The validation layer: every class of hostile input is refused in one line, exit 2.

One test per class of failure: YAML alias bombs (every YAML entry point), image bombs
(PNG and PGM headers), path traversal through a world name, non-finite and absurd
parameters, resource limits, goals inside obstacles or on the map's corner, seeds out of
range, usage errors in one line, and ``config show`` printing every range.
"""

import dataclasses
import struct
import zlib

import numpy as np
import pytest

from sonarnav import safeload
from sonarnav.cli import main
from sonarnav.config import GROUPS, Config, ConfigError, preset
from sonarnav.geometry import MAX_GRID_CELLS, GridGeometry, Pose
from sonarnav.safeload import MAX_YAML_DEPTH, InputError, load_yaml, read_text
from sonarnav.sim.simulator import EpisodeError, check_task
from sonarnav.world import WorldError, load_world

BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n" \
       "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n"


def one_line_error(capsys, *argv: str) -> str:
    """Run the CLI; assert exit status 2 and one line on stderr; return that line."""
    assert main(list(argv)) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sonarnav: error: "), err
    return err


def png_header(width: int, height: int) -> bytes:
    """A PNG whose IHDR claims ``width`` x ``height`` 8-bit grey pixels (no pixel data)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data)))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0"))


def ros_map(tmp_path, image_name: str, image: bytes, name: str = "map"):
    (tmp_path / image_name).write_bytes(image)
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"image: {image_name}\nresolution: 0.05\norigin: [0, 0, 0]\n")
    return path


# ----------------------------------------------------------------- YAML alias bombs

@pytest.fixture(params=["libyaml", "python"])
def yaml_parser(request, monkeypatch):
    """Both ways ``load_yaml`` parses: libyaml's C parser (where PyYAML has it) and the
    pure-Python loader, which must refuse the same documents with the same messages."""
    if request.param == "libyaml" and not safeload.LIBYAML:
        pytest.skip("PyYAML was built without libyaml")
    monkeypatch.setattr(safeload, "LIBYAML", request.param == "libyaml")
    return request.param


def test_safe_yaml_refuses_anchors_aliases_and_deep_nesting(yaml_parser):
    with pytest.raises(InputError, match=r"f\.yaml: invalid YAML at line 1, column 4: "
                                         r"anchors and aliases"):
        load_yaml(BOMB, "f.yaml")
    with pytest.raises(InputError, match=f"nesting deeper than {MAX_YAML_DEPTH}"):
        load_yaml("[" * 1000 + "]" * 1000, "f.yaml")
    with pytest.raises(InputError, match="invalid YAML value"):
        load_yaml("x: " + "9" * 5000, "f.yaml")
    with pytest.raises(InputError, match="line 2, column 4: anchors and aliases"):
        load_yaml("a: 1\nb: &x [1]\n", "f.yaml")
    assert load_yaml("a: [1, 2]", "f.yaml") == {"a": [1, 2]}


def test_the_nesting_limit_is_the_same_for_both_parsers(yaml_parser):
    deepest = "[" * MAX_YAML_DEPTH + "]" * MAX_YAML_DEPTH      # scalars never nest deeper
    assert load_yaml(deepest, "f.yaml") is not None
    with pytest.raises(InputError, match="nesting deeper"):
        load_yaml("[" * MAX_YAML_DEPTH + "1" + "]" * MAX_YAML_DEPTH, "f.yaml")


@pytest.mark.parametrize("entry", ["shape world", "ros map", "config", "set"])
def test_every_yaml_entry_point_refuses_an_alias_bomb(entry, tmp_path, capsys):
    path = tmp_path / "bomb.yaml"
    if entry == "shape world":
        path.write_text("bounds: [0, 0, 6, 6]\n" + BOMB.replace("a:", "description:", 1))
        argv = ["fly", "--world", str(path)]
    elif entry == "ros map":
        path.write_text("image: x.pgm\nresolution: 0.05\norigin: &o [0, 0, 0]\nmode: *o\n")
        argv = ["fly", "--world", str(path)]
    elif entry == "config":
        path.write_text(BOMB)
        argv = ["fly", "--config", str(path)]
    else:
        argv = ["fly", "--set", "planner.mu1=&a [1, *a]"]
    assert "anchors and aliases" in one_line_error(capsys, *argv, "--out", str(tmp_path))


def test_yaml_syntax_error_is_one_line_with_line_and_column(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("planner:\n  mu1: 5\n mu2: [\n")
    err = one_line_error(capsys, "fly", "--config", str(path))
    assert f"{path}: invalid YAML at line" in err


def test_non_utf8_files_are_named(tmp_path, capsys):
    for suffix in (".yaml", ".txt"):
        path = tmp_path / f"latin1{suffix}"
        path.write_bytes(b"name: caf\xe9\n")
        err = one_line_error(capsys, "fly", "--world", str(path))
        assert f"{path}: world file is not UTF-8 text" in err
    with pytest.raises(InputError, match="config file is not UTF-8"):
        read_text(path, "config file")


# ----------------------------------------------------------------- image bombs

@pytest.mark.parametrize(("name", "image"), [
    ("big.png", png_header(9000, 9000)),
    ("big.pgm", b"P5\n100000 100000\n255\n\0\0\0\0"),
    ("wide.pgm", f"P5\n{MAX_GRID_CELLS + 1} 1\n255\n".encode() + b"\0"),
])
def test_image_size_is_checked_from_the_header(name, image, tmp_path):
    path = ros_map(tmp_path, name, image)
    with pytest.raises(WorldError, match=rf"map\.yaml: key 'image'.*{name}.*"
                                         rf"({MAX_GRID_CELLS:,} are accepted|larger than)"):
        load_world(path)


def test_a_truncated_image_is_refused_with_its_name(tmp_path):
    path = ros_map(tmp_path, "cut.png", png_header(40, 40))
    with pytest.raises(WorldError, match="cannot read image .*cut.png"):
        load_world(path)


def test_grid_geometry_refuses_too_many_cells():
    GridGeometry(0, 0, 0.05, 4000, 4000)          # a 200 m square at 0.05 m is fine
    with pytest.raises(ValueError, match="too large"):
        GridGeometry(0, 0, 0.05, 5001, 5000)
    with pytest.raises(ValueError, match="finite"):
        GridGeometry.covering(0, 0, float("inf"), 1, 0.1)


# ----------------------------------------------------------------- path traversal

@pytest.mark.parametrize("name", ["../escape", "/etc/x", ".hidden", "a/b", "", "x" * 81])
def test_world_names_that_could_leave_the_output_folder_are_refused(name, tmp_path, capsys):
    path = tmp_path / "w.yaml"
    path.write_text(f"name: '{name}'\nbounds: [0, 0, 6, 6]\nstart: [1, 1]\ngoal: [5, 5]\n")
    out = tmp_path / "out"
    assert "key 'name' must be" in one_line_error(capsys, "fly", "--world", str(path),
                                                  "--out", str(out))
    assert not any(tmp_path.rglob("*.png"))


def test_a_file_stem_becomes_a_safe_default_name(tmp_path):
    path = tmp_path / "my room (v2).yaml"
    path.write_text("bounds: [0, 0, 6, 6]\n")
    assert load_world(path).name == "my_room__v2_"


# ----------------------------------------------------------------- parameters

ABSURD = [
    "planner.mu1=.inf", "planner.r_buffer_m=.inf", "planner.window_cells=1001",
    "grid.cell_m=0.0001", "grid.cell_m=1000", "vehicle.max_speed_mps=1e300",
    "vehicle.max_accel_mps2=1e-300", "planner.vff_repulsion=-1", "planner.vff_attraction=-1",
    "planner.smoothing_l=1000000", "planner.n_g=1000", "sonar.noise_frac=.nan",
    "sim.time_limit_s=1e9", "sim.physics_dt_s=0", "planner.discount=0",
    "planner.max_expansions=100000000", "vehicle.radius_m=-0.1", "sonar.p_miss=1.5",
]


@pytest.mark.parametrize("assignment", ABSURD)
def test_absurd_and_non_finite_parameters_are_refused(assignment):
    key = assignment.split("=")[0]
    with pytest.raises(ConfigError, match=rf"^{key} must be a finite number in [\[(]"):
        Config().with_overrides([assignment])


@pytest.mark.parametrize(("assignments", "message"), [
    (["planner.smoothing_l=40"], "smoothing_l must be <= "),
    (["planner.max_expansions=0", "planner.n_g=9"], "n_g must be <= 6 when"),
    (["sim.time_limit_s=20000", "sim.physics_dt_s=0.01"], "ticks per episode"),
])
def test_combinations_that_would_hang_are_refused(assignments, message):
    with pytest.raises(ConfigError, match=message):
        Config().with_overrides(assignments)


def test_every_field_has_a_unit_range_and_meaning_and_defaults_are_inside():
    for name in ("default", "thesis-literal"):
        config = preset(name)
        for group, cls in GROUPS.items():
            for f in dataclasses.fields(config.group(cls)):
                assert f.metadata.get("meaning"), f.name
                assert "unit" in f.metadata, f.name
                accepted = f.metadata["range"]
                value = getattr(config.group(cls), f.name)
                assert accepted is None or value in accepted, (group, f.name)


def test_config_show_lists_every_parameter_with_its_range(capsys):
    assert main(["config", "show"]) == 0
    out = capsys.readouterr().out
    assert "  cell_m: 0.15" in out and "# m; [0.02, 2]; cell side" in out
    count = sum(len(dataclasses.fields(cls)) for cls in GROUPS.values())
    assert out.count(" # ") == count


@pytest.mark.parametrize("fmt", ["yaml", "toml"])
def test_config_show_reads_back_as_a_config_file(fmt, tmp_path, capsys):
    assert main(["config", "show", "--preset", "thesis-literal", "--format", fmt,
                 "--set", "planner.mu1=6.5"]) == 0
    path = tmp_path / f"params.{fmt}"
    path.write_text(capsys.readouterr().out)
    expected = preset("thesis-literal").with_overrides(["planner.mu1=6.5"])
    assert Config.load(path) == expected


def test_toml_config_unknown_key_gets_a_suggestion(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text("[planner]\nmu_1 = 6\n")
    assert "did you mean 'mu1'" in one_line_error(capsys, "fly", "--config", str(path))
    path.write_text("[planner\n")
    assert "c.toml: invalid TOML" in one_line_error(capsys, "fly", "--config", str(path))


# ----------------------------------------------------------------- tasks and seeds

def test_goal_is_checked_like_the_start():
    world = load_world("room")
    x_min, y_min, x_max, y_max = world.bounds
    start = world.start
    assert start is not None
    with pytest.raises(EpisodeError, match="goal .* inside or touching an obstacle"):
        check_task(world, start, (x_min, y_min), 0.27)          # the map's corner
    with pytest.raises(EpisodeError, match="goal .* outside the map"):
        check_task(world, start, (x_max + 1, y_max), 0.27)
    iy, ix = np.argwhere(world.occupied[5:-5, 5:-5])[0] + 5     # an inner obstacle cell
    inside = world.geometry.cell_to_world(ix, iy)
    with pytest.raises(EpisodeError, match="goal .* inside or touching an obstacle"):
        check_task(world, start, (float(inside[0]), float(inside[1])), 0.27)
    check_task(world, start, world.goal, 0.27)
    with pytest.raises(ValueError, match="finite"):
        Pose(float("nan"), 0, 0)


@pytest.mark.parametrize("seed", ["-1", str(2**63), "1.5", "many"])
def test_seed_out_of_range_is_a_one_line_usage_error(seed, tmp_path, capsys):
    for command in (["fly"], ["montecarlo", "--worlds", "room", "--db",
                              str(tmp_path / "r.db")]):
        err = one_line_error(capsys, *command, "--seed", seed)
        assert "argument --seed" in err
    assert not (tmp_path / "r.db").exists()


@pytest.mark.parametrize(("argv", "message"), [
    (["montecarlo", "--worlds", "room", "--runs", "1000000000"], "argument --runs"),
    (["montecarlo", "--worlds", "room", "--workers", "100000"], "argument --workers"),
    (["fly", "--start", "1", "2"], "argument --start: expected 3 arguments"),
    (["fly", "--inspect", "x"], "argument --inspect: invalid int value"),
    (["frobnicate"], "argument COMMAND: invalid choice"),
    (["config", "show", "--format", "json"], "argument --format: invalid choice"),
])
def test_usage_errors_are_one_line(argv, message, capsys):
    assert message in one_line_error(capsys, *argv)


def test_experiment_size_is_bounded_before_anything_is_built():
    from sonarnav.evaluation.experiment import (
        MAX_EPISODES,
        MAX_TASKS,
        make_experiment,
        random_experiment,
    )
    from sonarnav.evaluation.tasks import Task, TaskError

    task = Task("room", Pose(2, 2, 0), (5, 5), "t")
    with pytest.raises(TaskError, match=f"at most {MAX_EPISODES:,} episodes"):
        make_experiment([task] * 1000, ["vfh"], runs=101)
    with pytest.raises(TaskError, match=f"at most {MAX_TASKS:,} tasks"):
        random_experiment(["room"] * 2, ["vfh"], n_tasks=MAX_TASKS // 2 + 1)


def test_trace_size_is_bounded(capsys):
    err = one_line_error(capsys, "fly", "--time-limit", "9000",
                         "--set", "sim.snapshot_interval_s=0.01")
    assert "MiB are accepted" in err
