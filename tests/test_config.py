import math

import pytest

from sonarnav.config import Config, ConfigError, preset
from sonarnav.planning.histogram import d_max_cells


def test_thesis_preset_derived_values():
    c = preset("default")
    assert c.vehicle.max_speed_mps == pytest.approx(1.524)
    assert c.vehicle.max_yaw_rate == pytest.approx(math.pi / 3)
    assert c.sonar.half_angle == pytest.approx(math.pi / 6)
    assert d_max_cells(c.planner.window_cells) == 16


def test_unknown_keys_are_rejected_with_a_suggestion():
    with pytest.raises(ConfigError, match="did you mean 'mu1'"):
        Config.from_dict({"planner": {"mu_1": 6}})
    with pytest.raises(ConfigError, match="unknown config group 'planer'.*'planner'"):
        Config.from_dict({"planer": {}})
    with pytest.raises(ConfigError, match="preset"):
        preset("nope")


def test_values_are_type_checked():
    with pytest.raises(ConfigError, match="planner.n_g must be an integer"):
        Config.from_dict({"planner": {"n_g": 2.5}})
    with pytest.raises(ConfigError, match="sonar.noise_frac must be a number"):
        Config.from_dict({"sonar": {"noise_frac": "lots"}})
    assert Config.from_dict({"grid": {"devote_on_miss": "false"}}).grid.devote_on_miss is False


def test_overrides_and_yaml_round_trip(tmp_path):
    c = Config().with_overrides(["planner.mu1=7", "sim.time_limit_s=60"])
    assert c.planner.mu1 == 7.0 and c.sim.time_limit_s == 60.0
    path = tmp_path / "params.yaml"
    path.write_text("planner:\n  n_g: 3\n")
    assert Config.load(path).planner.n_g == 3
    assert Config.from_dict(c.to_dict()) == c
    with pytest.raises(ConfigError, match="group.key=value"):
        Config().with_overrides(["mu1=3"])


def test_config_file_errors_name_the_file(tmp_path):
    with pytest.raises(ConfigError, match="missing.yaml"):
        Config.load(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("planner: [1, 2\n")
    with pytest.raises(ConfigError, match="bad.yaml"):
        Config.load(bad)


def test_periods_must_be_whole_physics_ticks():
    # the EZ4's 49 ms is not a whole number of 10 ms ticks: refused, not rounded
    with pytest.raises(ConfigError, match=r"sonar.period_s \(0.049 s\) must be a whole "
                                          r"number of physics ticks.*e\.g\. 0\.05 s"):
        Config().with_overrides(["sonar.period_s=0.049"])
    with pytest.raises(ConfigError, match=r"sim.planner_period_s \(0.205 s\)"):
        Config().with_overrides(["sim.planner_period_s=0.205"])
    fine = Config().with_overrides(["sonar.period_s=0.049", "sim.physics_dt_s=0.007",
                                    "sim.planner_period_s=0.203"])
    assert fine.sonar.period_s == 0.049
