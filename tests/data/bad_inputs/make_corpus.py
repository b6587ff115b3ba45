"""Write the bad-input corpus: hostile files beside ``cases.jsonl``, one case a line.

Run from anywhere: ``python tests/data/bad_inputs/make_corpus.py``. Each case is
``{"id", "argv", "match"}``: the ``sonarnav`` arguments (``{corpus}`` is this folder,
``{tmp}`` a fresh temporary folder) and a regular expression the one-line error on stderr
must match; every case must exit with status 2 (``tests/test_bad_inputs.py``).
"""

from __future__ import annotations

import json
import sqlite3
import struct
import zlib
from pathlib import Path

HERE = Path(__file__).resolve().parent
FILES = HERE / "files"

BOMB = ("a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
        "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: [*c, *c, *c, *c, *c, *c, *c, *c]\n")
WORLD = "bounds: [0, 0, 6, 6]\nstart: [1, 1, 0]\ngoal: [5, 5]\n"
ROS = "image: ok.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"

cases: list[dict] = []


def case(name: str, argv: list[str], match: str) -> None:
    cases.append({"id": name, "argv": argv, "match": match})


def write(name: str, data: str | bytes) -> str:
    path = FILES / name
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return "{corpus}/files/" + name


def png(width: int, height: int, body: bytes | None = None) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data)))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = zlib.compress(body if body is not None else b"\0")
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + \
        chunk(b"IEND", b"")


def fly_world(name: str, text: str | bytes, match: str, suffix: str = ".yaml") -> None:
    case(f"world-{name}", ["fly", "--world", write(f"world_{name}{suffix}", text)], match)


def shape_worlds() -> None:
    w = fly_world
    w("alias-bomb", WORLD + BOMB.replace("a:", "description:", 1), "anchors and aliases")
    w("alias-in-shapes", WORLD + "shapes:\n  - &s {type: circle, center: [3, 3], "
      "radius: 0.5}\n  - *s\n", "anchors and aliases")
    w("deep-nesting", WORLD + "description: " + "[" * 200 + "]" * 200 + "\n", "nesting deeper")
    w("syntax", WORLD + "shapes: [\n", r"invalid YAML at line \d+, column \d+")
    w("tab-indent", "bounds: [0, 0, 6, 6]\nshapes:\n\t- {type: rect}\n", "invalid YAML")
    w("not-utf8", b"name: caf\xe9\nbounds: [0, 0, 6, 6]\n", "is not UTF-8 text")
    w("binary", bytes(range(256)) * 4, "not UTF-8|invalid YAML")
    w("empty", "", "must be a mapping")
    w("top-list", "- 1\n- 2\n", "must be a mapping")
    w("top-scalar", "42\n", "must be a mapping")
    w("no-bounds", "name: x\n", "missing key 'bounds'")
    w("unknown-key", WORLD + "colour: red\n", "unknown key 'colour'")
    w("typo-key", WORLD.replace("bounds", "bound"), "did you mean 'bounds'")
    w("bounds-3", "bounds: [0, 0, 6]\n", "'bounds' must be a list of 4")
    w("bounds-nan", "bounds: [0, 0, .nan, 6]\n", "'bounds' must be a list of 4 finite")
    w("bounds-inf", "bounds: [0, 0, .inf, 6]\n", "finite numbers")
    w("bounds-1e5", "bounds: [-100000, -100000, 100000, 100000]\n", "cells; at most")
    w("bounds-1e308", "bounds: [0, 0, 1.0e+308, 6]\n", r"within ±100000")
    w("bounds-inverted", "bounds: [6, 0, 0, 6]\n", "min < max")
    w("bounds-strings", "bounds: [a, b, c, d]\n", "must be a list of 4")
    w("bounds-bools", "bounds: [true, 0, 6, 6]\n", "must be a list of 4")
    w("one-cell", "bounds: [0, 0, 6, 6]\nresolution_m: 6\n", "at least 4 cells")
    w("resolution-0", "bounds: [0, 0, 6, 6]\nresolution_m: 0\n", "'resolution_m' must be a "
      "positive")
    w("resolution-neg", "bounds: [0, 0, 6, 6]\nresolution_m: -0.05\n", "positive number")
    w("resolution-tiny", "bounds: [0, 0, 6, 6]\nresolution_m: 1.0e-06\n", "cells; at most")
    w("resolution-str", "bounds: [0, 0, 6, 6]\nresolution_m: fine\n", "positive number")
    w("kind", WORLD + "kind: maze\n", "'kind' must be one of")
    for label, name in (("dotdot", "../../escape"), ("abs", "/tmp/x"), ("slash", "a/b"),
                        ("dot", ".hidden"), ("empty", "''"), ("long", "x" * 90),
                        ("list", "[a, b]"), ("nul", '"a\\0b"'), ("backslash", "'a\\\\b'")):
        w(f"name-{label}", f"name: {name}\n" + WORLD, "key 'name' must be")
    w("start-outside", "bounds: [0, 0, 6, 6]\nstart: [7, 1]\n", "'start' .* lies outside")
    w("goal-outside", "bounds: [0, 0, 6, 6]\ngoal: [1, -1]\n", "'goal' .* lies outside")
    w("start-nan", "bounds: [0, 0, 6, 6]\nstart: [.nan, 1]\n", "'start' must be")
    w("start-4", "bounds: [0, 0, 6, 6]\nstart: [1, 1, 0, 0]\n", "'start' must be")
    w("route-dict", WORLD + "route: {a: 1}\n", "'route' must be a list")
    w("route-bad", WORLD + "route: [[1]]\n", r"route\[0\]")
    w("shapes-dict", WORLD + "shapes: {a: 1}\n", "'shapes' must be a list")
    w("shape-type", WORLD + "shapes: [{type: star}]\n", "'type' must be one of")
    w("shape-no-type", WORLD + "shapes: [{center: [1, 1]}]\n", "'type' must be one of")
    w("shape-scalar", WORLD + "shapes: [5]\n", "'type' must be one of")
    w("circle-huge", WORLD + "shapes: [{type: circle, center: [3, 3], radius: 1.0e+308}]\n",
      "'radius' must be a positive number of metres, at most")
    w("circle-zero", WORLD + "shapes: [{type: circle, center: [3, 3], radius: 0}]\n",
      "'radius' must be a positive")
    w("circle-missing", WORLD + "shapes: [{type: circle, center: [3, 3]}]\n",
      "missing key.* radius")
    w("circle-extra", WORLD + "shapes: [{type: circle, center: [3, 3], radius: 1, r: 2}]\n",
      "unknown key 'r'")
    w("rect-inverted", WORLD + "shapes: [{type: rect, min: [3, 3], max: [1, 1]}]\n",
      "must be below and left")
    w("rect-inf", WORLD + "shapes: [{type: rect, min: [0, 0], max: [.inf, 1]}]\n",
      "'max' must be a list of 2 finite")
    w("polygon-2", WORLD + "shapes: [{type: polygon, points: [[0, 0], [1, 1]]}]\n",
      "3 to 1000")
    w("polygon-many", WORLD + "shapes: [{type: polygon, points: ["
      + ", ".join(f"[{i % 6}, {i % 5}]" for i in range(1500)) + "]}]\n", "3 to 1000")
    w("wall-same", WORLD + "shapes: [{type: wall, from: [1, 1], to: [1, 1]}]\n",
      "must differ")
    w("wall-thick", WORLD + "shapes: [{type: wall, from: [1, 1], to: [2, 2], "
      "thickness: -1}]\n", "'thickness' must be a positive")
    w("solid-str", WORLD + "shapes: [{type: circle, center: [3, 3], radius: 1, "
      "solid: maybe}]\n", "'solid' must be true or false")
    w("python-tag", WORLD + "description: !!python/object/apply:os.system [ls]\n",
      "could not determine a constructor")
    w("huge-int", WORLD + "description: " + "9" * 5000 + "\n", "invalid YAML value")
    w("suffix", "x", "unsupported world file type", suffix=".json")
    w("start-in-wall", "bounds: [0, 0, 6, 6]\nstart: [3, 3]\ngoal: [5, 5]\nshapes: "
      "[{type: circle, center: [3, 3], radius: 1}]\n", "start .* inside an obstacle")


def ros_maps() -> None:
    write("ok.pgm", b"P5\n8 8\n255\n" + bytes([254]) * 64)
    w = fly_world
    w("ros-alias", ROS + "mode: &m trinary\nnegate: *m\n", "anchors and aliases")
    w("ros-no-image", "resolution: 0.05\norigin: [0, 0, 0]\n", r"missing key\(s\) image")
    w("ros-image-missing", ROS.replace("ok.pgm", "nothere.pgm"), "image file .* not found")
    w("ros-image-list", ROS.replace("ok.pgm", "[a]"), "'image' must be a file name")
    w("ros-res-0", ROS.replace("0.05", "0"), "'resolution' must be in")
    w("ros-res-inf", ROS.replace("0.05", ".inf"), "'resolution' must be a finite number")
    w("ros-res-huge", ROS.replace("0.05", "1.0e+300"), "'resolution' must be in")
    w("ros-origin-2", ROS.replace("[0, 0, 0]", "[0, 0]"), r"'origin' must be \[x, y, yaw\]")
    w("ros-origin-yaw", ROS.replace("[0, 0, 0]", "[0, 0, 0.5]"), "only yaw 0")
    w("ros-origin-huge", ROS.replace("[0, 0, 0]", "[1.0e+300, 0, 0]"), "origin_x must be")
    w("ros-origin-nan", ROS.replace("[0, 0, 0]", "[.nan, 0, 0]"), "finite number")
    w("ros-negate", ROS + "negate: 2\n", "'negate' must be 0 or 1")
    w("ros-thresh", ROS + "occupied_thresh: 1.5\n", "'occupied_thresh' must be in")
    w("ros-thresh-order", ROS + "occupied_thresh: 0.1\nfree_thresh: 0.5\n",
      "must be below 'occupied_thresh'")
    w("ros-mode", ROS + "mode: fancy\n", "'mode' must be one of")
    w("ros-unknown", ROS + "colour: 1\n", r"unknown key\(s\) colour")
    for name, data in (("png-9000", png(9000, 9000)), ("png-65535", png(65535, 65535)),
                       ("png-wide", png(9_000_000, 1)),
                       ("pgm-1e5", b"P5\n100000 100000\n255\n\0\0"),
                       ("pgm-3000", b"P5\n3000 3000\n255\n\0"),
                       ("pgm-truncated", b"P5\n64 64\n255\n" + b"\0" * 10),
                       ("png-truncated", png(64, 64)),
                       ("png-garbage-body", png(8, 8, b"\xff" * 3)),
                       ("text-as-png", b"this is not an image"),
                       ("pgm-bad-header", b"P5\n-3 4\n255\n"),
                       ("empty-image", b"")):
        suffix = ".png" if name.startswith(("png", "text", "empty")) else ".pgm"
        image = write(f"img_{name}{suffix}", data).split("/")[-1]
        w(name, ROS.replace("ok.pgm", image),
          r"key 'image': .*(are accepted|larger than|cannot read image)")


def ascii_maps() -> None:
    w = fly_world
    w("ascii-char", "....\n.x..\n....\n", "contains 'x'", suffix=".txt")
    w("ascii-ragged", "....\n...\n....\n", "line 2 has 3 characters", suffix=".txt")
    w("ascii-empty", "\n\n\n", "empty ASCII map", suffix=".txt")
    w("ascii-latin1", b"..\xe9.\n....\n", "is not UTF-8 text", suffix=".txt")
    w("ascii-nul", "..\0.\n....\n", "contains", suffix=".txt")
    w("ascii-tabs", "..\t.\n....\n", "contains", suffix=".txt")


def config_files() -> None:
    def c(name: str, text: str | bytes, match: str, suffix: str = ".yaml") -> None:
        case(f"config-{name}", ["fly", "--config", write(f"config_{name}{suffix}", text)],
             match)
    c("alias-bomb", BOMB, "anchors and aliases")
    c("alias-value", "planner:\n  mu1: &x 6\n  mu1_proj: *x\n", "anchors and aliases")
    c("syntax", "planner:\n  mu1: 5\n mu2: [\n", r"invalid YAML at line")
    c("not-utf8", b"planner:\n  mu1: \xff\n", "not UTF-8")
    c("top-list", "- planner\n", "must be a mapping of groups")
    c("group-list", "planner: [1, 2]\n", "group 'planner' must be a mapping")
    c("unknown-group", "planer: {mu1: 6}\n", "did you mean 'planner'")
    c("unknown-key", "planner: {mu_1: 6}\n", "did you mean 'mu1'")
    c("int-key", "planner: {1: 6}\n", "unknown key in group 'planner' '?1")
    c("nan", "planner: {mu1: .nan}\n", r"planner.mu1 must be a finite number in")
    c("inf", "vehicle: {max_speed_mps: .inf}\n", "max_speed_mps must be a finite number")
    c("str-number", "planner: {mu1: lots}\n", "planner.mu1 must be a number")
    c("float-int", "planner: {n_g: 2.5}\n", "planner.n_g must be an integer")
    c("bool-number", "planner: {mu1: true}\n", "planner.mu1 must be a number")
    c("number-bool", "grid: {devote_on_miss: 7}\n", "must be true or false")
    c("huge-int", "planner: {n_g: " + "9" * 400 + "}\n", "planner.n_g must be an integer")
    c("window", "planner: {window_cells: 1001}\n", "window_cells must be a finite number in")
    c("hang", "planner: {n_g: 12, max_expansions: 0}\n", "n_g must be <= 6 when")
    c("ticks", "sim: {time_limit_s: 36000, physics_dt_s: 0.0001}\n", "ticks per episode")
    case("config-missing", ["fly", "--config", "{corpus}/files/none.yaml"],
         "cannot read config file")
    c("toml-syntax", "[planner\nmu1 = 6\n", "invalid TOML", suffix=".toml")
    c("toml-unknown", "[planner]\nmu_1 = 6\n", "did you mean 'mu1'", suffix=".toml")
    c("toml-group", "[planer]\nmu1 = 6\n", "did you mean 'planner'", suffix=".toml")
    c("toml-nan", "[planner]\nmu1 = nan\n", "finite number", suffix=".toml")
    c("toml-inf", "[sim]\ntime_limit_s = inf\n", "finite number", suffix=".toml")
    c("toml-string", "[planner]\nmu1 = \"six\"\n", "must be a number", suffix=".toml")
    c("toml-table", "[planner.mu1]\nx = 1\n", "must be a number", suffix=".toml")
    c("toml-top-key", "mu1 = 6\n", "group 'mu1' must be a mapping|unknown config group",
      suffix=".toml")
    c("toml-not-utf8", b"[planner]\nmu1 = 6 # \xe9\n", "not UTF-8", suffix=".toml")
    c("toml-array", "[[planner]]\nmu1 = 6\n", "group 'planner' must be a mapping",
      suffix=".toml")
    case("config-directory", ["fly", "--config", "{corpus}/files"], "not a regular file")


def overrides() -> None:
    import dataclasses
    import sys

    sys.path.insert(0, str(HERE.parents[2] / "src"))
    import sonarnav.planning  # noqa: F401  (registers the planners' parameter groups)
    from sonarnav.config import GROUPS

    for group, cls in GROUPS.items():
        for f in dataclasses.fields(cls):
            key = f"{group}.{f.name}"
            accepted = f.metadata.get("range")
            if accepted is None:
                case(f"set-{key}-word", ["fly", "--set", f"{key}=maybe"],
                     rf"{key} must be one of" if f.metadata.get("choices")
                     else rf"{key} must be true or false")
                continue
            case(f"set-{key}-nan", ["fly", "--set", f"{key}=.nan"],
                 rf"{key} must be an integer" if f.type == "int"
                 else rf"{key} must be a finite number in")
            too_big = (accepted.hi or 0) * 10 + 1e6
            case(f"set-{key}-big", ["fly", "--set", f"{key}={too_big:.0f}"],
                 rf"{key} must be a finite number in")
    for text, match in (("planner.mu1=&a [1, *a]", "anchors and aliases"),
                        ("planner.mu1=[", "invalid YAML"), ("planner.mu1=" + "[" * 100,
                                                            "nesting deeper|invalid YAML"),
                        ("planner.mu1={a: 1}", "must be a number"),
                        ("planner.mu1=!!python/name:os.system", "constructor"),
                        ("mu1=6", "group.key=value"), ("planner.mu1", "group.key=value"),
                        ("plan.mu1=6", "unknown config group 'plan'"),
                        ("planner.mu=6", r"did you mean 'mu\d'"),
                        ("planner.mu1.x=6", "unknown key in group 'planner'"),
                        ("=6", "group.key=value"), ("planner.=6", "unknown key"),
                        ("planner.n_g=1e400", "must be an integer"),
                        ("planner.mu1=1", "mu1 > mu2 \\+ mu3"),
                        ("grid.initial=10", "below grid.threshold"),
                        ("grid.threshold=30", "threshold must be in"),
                        ("sonar.max_range_m=0.1", "min_range_m < max_range_m"),
                        ("planner.n_sectors=7", "must divide 360"),
                        ("planner.window_cells=32", "odd"),
                        ("planner.smoothing_l=40", "smoothing_l must be <="),
                        ("sonar.period_s=0.049", "whole number of physics ticks")):
        case(f"set-{len(cases)}", ["fly", "--set", text], match)


def cli_numbers() -> None:
    for argv, match in (
            (["fly", "--seed", "-1"], "argument --seed"),
            (["fly", "--seed", str(2**63)], "argument --seed"),
            (["fly", "--seed", "1e3"], "argument --seed: '1e3' is not an integer"),
            (["fly", "--time-limit", "nan"], "time_limit_s must be a finite number"),
            (["fly", "--time-limit", "-1"], "time_limit_s must be a finite number"),
            (["fly", "--time-limit", "inf"], "time_limit_s must be a finite number"),
            (["fly", "--goal-tolerance", "0"], "goal_tolerance_m must be a finite number"),
            (["fly", "--goal-tolerance", "x"], "argument --goal-tolerance: invalid float"),
            (["fly", "--start", "nan", "1", "0"], "finite"),
            (["fly", "--start", "1", "1"], "expected 3 arguments"),
            (["fly", "--world", "room", "--goal", "0", "0"], "goal .* inside or touching"),
            (["fly", "--world", "room", "--goal", "1e308", "0"], "goal .* outside the map"),
            (["fly", "--world", "room", "--start", "0", "0", "0"], "start .* inside or touch"),
            (["fly", "--world", "room", "--goal", "inf", "1"], "outside the map"),
            (["fly", "--inspect", "-1"], "--inspect takes a decision number >= 0"),
            (["fly", "--planner", "astar"], "unknown planner 'astar'"),
            (["fly", "--world", "nowhere"], "unknown world 'nowhere'"),
            (["fly", "--frobnicate"], "unrecognized arguments"),
            (["fly", "--time-limit", "9000", "--set", "sim.snapshot_interval_s=0.01"],
             "MiB are accepted"),
            (["nosuchcommand"], "invalid choice"),
            (["config", "show", "--format", "json"], "argument --format: invalid choice"),
            (["config"], "required: ACTION"),
            (["montecarlo", "--worlds", "room", "--runs", "0"], "argument --runs"),
            (["montecarlo", "--worlds", "room", "--runs", "1000000000"], "argument --runs"),
            (["montecarlo", "--worlds", "room", "--runs", "x"], "argument --runs"),
            (["montecarlo", "--worlds", "room", "--workers", "0"], "argument --workers"),
            (["montecarlo", "--worlds", "room", "--workers", "99999"], "argument --workers"),
            (["montecarlo", "--worlds", "room", "--seed", "-5"], "argument --seed"),
            (["montecarlo", "--worlds", "room", "--seed", str(2**64)], "argument --seed"),
            (["montecarlo"], "one of the arguments --worlds --tasks --benchmark is required"),
            (["montecarlo", "--worlds", "room", "--tasks", "x.csv"], "not allowed with"),
            (["montecarlo", "--worlds", "room", "--dask", "tcp://x", "--workers", "2"],
             "remote Dask cluster"),
            (["reproduce", "--runs", "0"], "argument --runs"),
            (["reproduce", "--seed", "-1"], "argument --seed"),
            (["report"], "required: DB"),
            (["report", "{tmp}/missing.db"], "does not exist")):
        case(f"cli-{len(cases)}", argv, match)


def tasks_files() -> None:
    header = "world,start_x,start_y,start_yaw,goal_x,goal_y\n"

    def t(name: str, text: str | bytes, match: str) -> None:
        case(f"tasks-{name}", ["montecarlo", "--tasks", write(f"tasks_{name}.csv", text),
                               "--db", "{tmp}/r.db", "--workers", "1"], match)
    t("no-columns", "world,start_x\nroom,1\n", r"missing column\(s\)")
    t("empty", "", r"missing column\(s\)")
    t("nan", header + "room,nan,1,0,5,5\n", "is not a finite number")
    t("inf", header + "room,1,1,0,inf,5\n", "is not a finite number")
    t("word", header + "room,one,1,0,5,5\n", "is not a finite number")
    t("short-row", header + "room,1,1,0,5\n", "expected 6 fields")
    t("long-row", header + "room,1,1,0,5,5,7\n", "expected 6 fields")
    t("no-world", header + ",1,1,0,5,5\n", "column world: empty")
    t("unknown-world", header + "atlantis,1,1,0,5,5\n", "unknown world 'atlantis'")
    t("dup-id", "task_id," + header + "a,room,2,2,0,5,5\na,room,2,2,0,6,6\n", "repeats row")
    t("start-wall", header + "room,0,0,0,5,5\n", "start .* inside or touching")
    t("goal-wall", header + "room,2,2,0,0,0\n", "goal .* inside or touching")
    t("goal-off-map", header + "room,2,2,0,99,5\n", "goal .* outside the map")
    t("latin1", (header + "caf\xe9,1,1,0,5,5\n").encode("latin-1"), "not UTF-8 text")
    t("nul", header + "room,1\0,1,0,5,5\n", "not a readable CSV file|is not a finite number")
    t("huge-field", header + "room," + "1" * 200_000 + ",1,0,5,5\n",
      "not a readable CSV file|field larger than")
    t("huge-number", header + "room,1e400,1,0,5,5\n", "is not a finite number")
    t("binary", bytes(range(256)), "not UTF-8 text|missing column")
    case("tasks-missing", ["montecarlo", "--tasks", "{tmp}/none.csv", "--db", "{tmp}/r.db"],
         "cannot read tasks file")


def databases() -> None:
    def d(name: str, make, match: str) -> None:
        path = FILES / f"db_{name}.db"
        path.unlink(missing_ok=True)
        make(path)
        for command in (["report", f"{{corpus}}/files/db_{name}.db"],
                        ["montecarlo", "--worlds", "room", "--runs", "1", "--db",
                         f"{{corpus}}/files/db_{name}.db", "--workers", "1"]):
            case(f"db-{name}-{command[0]}", command, match)

    def sql(*statements):
        def make(path: Path) -> None:
            with sqlite3.connect(path) as conn:
                for statement in statements:
                    conn.execute(statement)
            conn.close()
        return make

    d("garbage", lambda p: p.write_bytes(b"SQLite format 2\0" + b"\x13" * 600),
      "not an SQLite database")
    d("foreign", sql("CREATE TABLE people (name TEXT)"), "not a sonarnav results DB")
    d("partial", sql("CREATE TABLE schema_version (version INTEGER)",
                     "INSERT INTO schema_version VALUES (1)"), "partial schema")
    d("version-9", sql("CREATE TABLE schema_version (version INTEGER)",
                       "INSERT INTO schema_version VALUES (9)", "CREATE TABLE experiments (x)",
                       "CREATE TABLE episodes (x)", "CREATE TABLE paths (x)"),
      "schema version 9")
    d("two-versions", sql("CREATE TABLE schema_version (version INTEGER)",
                          "INSERT INTO schema_version VALUES (1)",
                          "INSERT INTO schema_version VALUES (1)",
                          "CREATE TABLE experiments (x)", "CREATE TABLE episodes (x)",
                          "CREATE TABLE paths (x)"), "schema version None")
    case("db-directory", ["montecarlo", "--worlds", "room", "--runs", "1", "--db",
                          "{corpus}/files"], "--db .*: is a directory")
    case("db-directory-report", ["report", "{corpus}/files"], "is a directory")


def main() -> None:
    FILES.mkdir(exist_ok=True)
    for old in FILES.iterdir():
        old.unlink()
    for part in (shape_worlds, ros_maps, ascii_maps, config_files, overrides, cli_numbers,
                 tasks_files, databases):
        part()
    ids = [c["id"] for c in cases]
    assert len(ids) == len(set(ids)), "case ids must be unique"
    with (HERE / "cases.jsonl").open("w", encoding="utf-8") as out:
        for c in cases:
            out.write(json.dumps(c) + "\n")
    print(f"{len(cases)} cases, {len(list(FILES.iterdir()))} files")


if __name__ == "__main__":
    main()
