"""Parameter groups owned by their code: planner groups registered beside the planners,
the old spellings of moved keys (``schema.ALIASES``) read everywhere, stored experiments
keeping their ids, and booleans from files."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

import sonarnav.planning  # noqa: F401  (registers the planners' groups)
from sonarnav.cli import main
from sonarnav.config import (
    ALIASES,
    GROUPS,
    Config,
    ConfigError,
    PlannerConfig,
    check_ranges,
    groups,
    param,
    preset,
    register_group,
)
from sonarnav.config.schema import resolve
from sonarnav.evaluation.experiment import Experiment
from sonarnav.evaluation.store import ResultStore
from sonarnav.evaluation.tasks import Task
from sonarnav.geometry import Pose
from sonarnav.planning import make_planner
from sonarnav.planning.bendy_ruler import BendyRulerConfig
from sonarnav.planning.route import RouteConfig
from sonarnav.planning.vff import VFFConfig

# the parameters of an experiment as version 0.1 stored them (``Config.to_dict()``):
# bendy.lookahead_m=3, vff.repulsion=0.02 and route.replan_s=2, spelled as they were then
STORED = json.loads((Path(__file__).parent / "data" / "stored_params_0.1.json").read_text())
OLD = ["planner.bendy_lookahead_m=3", "planner.vff_repulsion=0.02", "route.replan_s=2"]
NEW = ["bendy.lookahead_m=3", "vff.repulsion=0.02", "route.replan_s=2"]
TASKS = [Task("room", Pose(1.0, 1.0, 0.0), (5.0, 5.0), "room-0")]
# experiment_id of Experiment(TASKS, planners, 1, 7, config) as version 0.1 computed it
IDS_0_1 = {"default": "c6cd31183ecf", "thesis-literal": "04d51bf0071e",
           "tuned": "4de84d50bd88"}


def test_every_group_is_listed_held_ones_first_then_registered_by_name():
    assert list(groups()) == ["vehicle", "sonar", "grid", "planner", "sim", "faults",
                              "localization", "odometry", "bendy", "recovery", "route",
                              "sampling", "vff"]
    assert dict(GROUPS) == groups()
    assert groups()["bendy"] is BendyRulerConfig and groups()["route"] is RouteConfig


def test_planners_read_their_own_group_typed():
    config = Config().with_overrides(NEW)
    assert config.group(BendyRulerConfig).lookahead_m == 3.0
    assert config.group(VFFConfig) == VFFConfig(repulsion=0.02)
    assert config.group(RouteConfig).replan_s == 2.0
    assert config.group(PlannerConfig) is config.planner
    assert make_planner("bendy-ruler", config).lookahead == 3.0
    assert make_planner("vff", config).forces.repulsion == 0.02


def test_old_spellings_are_read_everywhere_and_give_the_same_parameters(tmp_path):
    new = Config().with_overrides(NEW)
    assert Config().with_overrides(OLD) == new
    assert Config.from_dict({"planner": {"bendy_lookahead_m": 3, "vff_repulsion": 0.02},
                             "route": {"replan_s": 2}}) == new
    path = tmp_path / "old.toml"
    path.write_text("[planner]\nbendy_lookahead_m = 3\nvff_repulsion = 0.02\n"
                    "[route]\nreplan_s = 2\n")
    assert Config.load(path) == new
    # the last assignment of a parameter counts, whichever spelling it uses
    assert Config().with_overrides([*OLD, "bendy.lookahead_m=4"]).group(
        BendyRulerConfig).lookahead_m == 4.0


def test_every_old_spelling_moved_to_a_key_that_exists():
    for old, new in ALIASES.items():
        group, key = old.split(".")
        assert resolve(group, key) == tuple(new.split("."))
        assert key not in {f.name for f in dataclasses.fields(groups()[group])}


def test_errors_name_the_key_as_it_was_spelled():
    with pytest.raises(ConfigError, match=r"^planner.bendy_lookahead_m must be a finite "):
        Config().with_overrides(["planner.bendy_lookahead_m=0"])
    with pytest.raises(ConfigError, match=r"^bendy.lookahead_m must be a finite "):
        Config().with_overrides(["bendy.lookahead_m=0"])
    with pytest.raises(ConfigError, match="did you mean 'bendy_lookahead_m'"):
        Config().with_overrides(["planner.bendy_lookahed_m=3"])
    with pytest.raises(ConfigError, match="did you mean 'lookahead_m'"):
        Config().with_overrides(["bendy.lookahed_m=3"])
    with pytest.raises(ConfigError, match="planner.vff_repulsion and vff.repulsion are one "
                                          "parameter"):
        Config.from_dict({"planner": {"vff_repulsion": 1}, "vff": {"repulsion": 2}})


def test_stored_experiments_keep_their_parameters_and_ids(tmp_path):
    old, new = Config.from_dict(STORED), Config().with_overrides(NEW)
    assert old == new and new.to_dict() == STORED
    for name in ("default", "thesis-literal"):
        assert Experiment(TASKS, ["vfh-star"], 1, 7, preset(name)).experiment_id == \
            IDS_0_1[name]
    tuned = Experiment(TASKS, ["bendy-ruler"], 1, 7, new)
    assert tuned.experiment_id == IDS_0_1["tuned"]
    store = ResultStore(tmp_path / "results.db")
    definition = tuned.definition()
    store.register(tuned.experiment_id, **(definition | {"params": STORED}))
    assert store.differences(tuned.experiment_id, definition) == []
    store.close()


def test_config_show_prints_the_registered_groups_under_their_new_keys(capsys):
    assert main(["config", "show", "--set", *OLD]) == 0
    out = capsys.readouterr().out
    assert "\nbendy:\n  lookahead_m: 3.0 " in out and "\nvff:\n  attraction: 1.0 " in out
    assert "\nroute:\n  map_cell_m: 0.075 " in out and "  replan_s: 2.0 " in out
    assert "bendy_lookahead_m" not in out and "vff_repulsion" not in out
    assert main(["config", "show", "--format", "toml"]) == 0
    assert "\n[bendy]\nlookahead_m = 2.4 " in capsys.readouterr().out


@pytest.mark.parametrize(("name", "text"), [
    ("faults.toml", '[faults]\ndead_pan = "yes"\n'),
    ("faults.yaml", 'faults:\n  dead_pan: "yes"\n'),
])
def test_a_boolean_from_a_file_must_be_a_boolean(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ConfigError, match=rf"{name}: faults.dead_pan must be true or false "
                                          r"\(unquoted\), got 'yes'"):
        Config.load(path)
    path.write_text(text.replace('"yes"', "true"))
    assert Config.load(path).faults.dead_pan is True
    # --set parses its value as YAML: yes is a boolean there
    assert Config().with_overrides(["faults.dead_pan=yes"]).faults.dead_pan is True


def test_registered_groups_are_checked_like_the_layers_own():
    with pytest.raises(ValueError, match="registered already"):
        register_group("bendy")(BendyRulerConfig)
    with pytest.raises(ValueError, match="lower-case identifier"):
        register_group("Bendy")(BendyRulerConfig)

    @dataclasses.dataclass(frozen=True)
    class Unregistered:
        gain: float = param(1.0, "", "a gain", 0, 2)

        def __post_init__(self) -> None:
            check_ranges(self)

    with pytest.raises(ConfigError, match="not a registered parameter group"):
        Config().group(Unregistered)
    with pytest.raises(ConfigError, match="bendy.cont_ratio must be a finite number"):
        BendyRulerConfig(cont_ratio=-1.0)


def test_a_config_holds_only_the_registered_groups_that_differ_from_their_defaults():
    tuned = BendyRulerConfig(lookahead_m=3.0)
    config = Config().replace(tuned, RouteConfig(), VFFConfig())
    assert config.registered == (tuned,) and config == Config().with_overrides(NEW[:1])
    assert Config().replace(sim=config.sim, planner=config.planner) == Config()
    assert config.replace(BendyRulerConfig()) == Config()
    assert Config().replace(dataclasses.replace(config.planner, mu1=6.0)).planner.mu1 == 6.0


def test_vfh_star_global_builds_its_map_and_local_config_from_the_route_group():
    config = Config().with_overrides(["route.map_cell_m=0.1", "route.map_model=voting"])
    planner = make_planner("vfh-star-global", config)
    assert planner.grid_config == dataclasses.replace(config.grid, cell_m=0.1,
                                                      miss_shadow=True, model="voting")
    assert planner.local.config.planner == dataclasses.replace(config.planner,
                                                               brake_travel=True)
    assert planner.local.config.grid == planner.grid_config


def test_a_config_made_before_the_planners_registered_their_groups_is_the_same():
    script = """
from sonarnav.config import Config, ConfigError
early = Config()
try:
    Config().with_overrides(["bendy.lookahead_m=3"])
except ConfigError as exc:
    print(exc)
import sonarnav.planning
print(early == Config(), "bendy_lookahead_m" in early.to_dict()["planner"])
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out == ["config group 'bendy' is registered by its planner's module: import "
                   "sonarnav.planning first", "True True"]


def test_groups_added_later_are_stored_only_when_changed():
    """localization and odometry came after experiments were stored: at their defaults
    they are not in ``to_dict`` (the form experiment ids hash), so those ids hold."""
    assert "localization" not in Config().to_dict() and "odometry" not in Config().to_dict()
    changed = Config().with_overrides(["localization.method=dead-reckoning"]).to_dict()
    assert changed["localization"]["method"] == "dead-reckoning"
    assert "odometry" not in changed                 # still at its defaults
    assert Config.from_dict(changed) == Config().with_overrides(
        ["localization.method=dead-reckoning"])


def test_a_key_added_to_a_stored_group_is_stored_only_away_from_its_default():
    """route.hysteresis_m came after experiments were stored: at its default it is left
    out (their ids stay), set it is stored and read back."""
    assert "hysteresis_m" not in Config().to_dict()["route"]
    changed = Config().with_overrides(["route.hysteresis_m=5"])
    assert changed.to_dict()["route"]["hysteresis_m"] == 5.0
    assert Config.from_dict(changed.to_dict()) == changed
    assert Config.from_dict(Config().to_dict()) == Config()
