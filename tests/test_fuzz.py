"""Property-based fuzzing of every loader and of the ``--set`` parser: whatever the input,
the result is a value or the loader's own one-line ``ValueError`` — never another
exception, a hang or a multi-line message."""

import dataclasses
import string
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sonarnav.config import GROUPS, Config, ConfigError
from sonarnav.safeload import InputError, load_toml, load_yaml
from sonarnav.world import WorldError
from sonarnav.world.mapio import check_map_meta, read_ascii_map, read_ros_map
from sonarnav.world.shapes import shape_world_from_doc

FUZZ = settings(max_examples=100, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])
KEYS = [f"{g}.{f.name}" for g, cls in GROUPS.items() for f in dataclasses.fields(cls)]
YAML_ALPHABET = string.printable + "&*!|>%@`{}[]é€\0"

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
documents = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=5),
    st.dictionaries(st.one_of(st.text(max_size=10), st.integers()), inner, max_size=5)),
    max_leaves=25)


def one_line(exc: Exception) -> None:
    assert "\n" not in str(exc) and str(exc)


@FUZZ
@given(st.text(YAML_ALPHABET, max_size=300))
def test_yaml_text_gives_a_value_or_one_input_error(text):
    try:
        load_yaml(text, "fuzz.yaml")
    except InputError as exc:
        one_line(exc)
        assert str(exc).startswith("fuzz.yaml: ")


@FUZZ
@given(st.text(string.printable + "é", max_size=200))
def test_toml_text_gives_a_value_or_one_input_error(text):
    try:
        load_toml(text, "fuzz.toml")
    except InputError as exc:
        one_line(exc)


@FUZZ
@given(st.sampled_from([*KEYS, "planner.nope", "planer.mu1", "mu1", "", "a.b.c"]),
       st.text(YAML_ALPHABET, max_size=40))
def test_set_assignments_give_a_config_or_one_config_error(key, value):
    try:
        config = Config().with_overrides([f"{key}={value}"])
    except ConfigError as exc:
        one_line(exc)
    else:
        assert Config.from_dict(config.to_dict()) == config


@FUZZ
@given(st.sampled_from(KEYS), st.one_of(st.floats(), st.integers(-10**20, 10**20)))
def test_numbers_outside_a_range_are_refused_inside_accepted(key, number):
    group, name = key.split(".")
    field = next(f for f in dataclasses.fields(GROUPS[group]) if f.name == name)
    accepted = field.metadata["range"]
    try:
        Config.from_dict({group: {name: number}})
    except ConfigError as exc:
        one_line(exc)
        refused = True
    else:
        refused = False
    if accepted is not None and float(number) not in accepted:
        assert refused


@FUZZ
@given(st.dictionaries(st.sampled_from([*GROUPS, "other"]),
                       st.dictionaries(st.sampled_from([k.split(".")[1] for k in KEYS]),
                                       documents, max_size=4), max_size=3))
def test_config_documents_give_a_config_or_one_config_error(doc):
    try:
        Config().merged(doc)
    except ConfigError as exc:
        one_line(exc)


@FUZZ
@given(st.one_of(documents, st.fixed_dictionaries(
    {"bounds": st.lists(st.floats(-1e6, 1e6), min_size=3, max_size=5)},
    optional={"resolution_m": scalars, "name": st.text(max_size=20), "start": documents,
              "goal": documents, "shapes": st.lists(st.dictionaries(
                  st.sampled_from(["type", "center", "radius", "min", "max", "points",
                                   "from", "to", "thickness", "solid"]),
                  st.one_of(st.sampled_from(["rect", "circle", "polygon", "wall"]),
                            documents), max_size=5), max_size=3)})))
def test_shape_world_documents_give_a_world_spec_or_one_world_error(doc):
    try:
        spec = shape_world_from_doc(doc, Path("fuzz.yaml"))
    except WorldError as exc:
        one_line(exc)
    else:
        assert spec.geometry().width >= 4


@FUZZ
@given(st.one_of(documents, st.fixed_dictionaries(
    {"image": st.one_of(st.just("map.pgm"), scalars), "resolution": scalars,
     "origin": documents},
    optional={"negate": scalars, "mode": scalars, "occupied_thresh": scalars,
              "free_thresh": scalars})))
def test_ros_map_documents_give_metadata_or_one_world_error(doc):
    try:
        meta = check_map_meta(doc, "fuzz.yaml")
    except WorldError as exc:
        one_line(exc)
    else:
        assert meta["resolution"] > 0 and meta["free_thresh"] < meta["occupied_thresh"]


@FUZZ
@given(st.text("#.\n x\t", max_size=200), st.one_of(st.floats(), st.integers()))
def test_ascii_maps_give_a_grid_or_one_world_error(text, resolution):
    try:
        occupied, geometry = read_ascii_map(text, resolution, source="fuzz.txt")
    except WorldError as exc:
        one_line(exc)
    else:
        assert occupied.shape == geometry.shape


@FUZZ
@given(st.binary(max_size=300), st.sampled_from(["png", "pgm"]))
def test_image_bytes_give_a_map_or_one_world_error(tmp_path, data, suffix):
    header = {"png": b"\x89PNG\r\n\x1a\n", "pgm": b"P5\n"}[suffix]
    (tmp_path / f"m.{suffix}").write_bytes(header + data)
    yaml_path = tmp_path / "m.yaml"
    yaml_path.write_text(f"image: m.{suffix}\nresolution: 0.05\norigin: [0, 0, 0]\n")
    try:
        ros = read_ros_map(yaml_path)
    except WorldError as exc:
        one_line(exc)
    else:
        assert ros.occupancy.dtype == np.int8


@FUZZ
@given(st.text(string.printable + "é\0", max_size=300))
def test_tasks_files_give_tasks_or_one_error(tmp_path, text):
    from sonarnav.cli.montecarlo import _read_tasks

    path = tmp_path / "tasks.csv"
    path.write_text("world,start_x,start_y,start_yaw,goal_x,goal_y\n" + text)
    try:
        _read_tasks(path)
    except ValueError as exc:
        one_line(exc)
