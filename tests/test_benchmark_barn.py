"""``sonarnav montecarlo --benchmark barn``: the shipped BARN tasks, flown by the BARN
Challenge's rules unless the command line says otherwise."""

import pytest

import sonarnav.cli.montecarlo as montecarlo
from sonarnav.cli import main


@pytest.fixture
def flown(monkeypatch):
    """The experiments ``sonarnav montecarlo`` would run (none is run)."""
    seen = []

    def capture(experiment, db, **options):
        seen.append(experiment)
        raise SystemExit(0)

    monkeypatch.setattr(montecarlo, "_run", capture)
    return seen


def test_barn_runs_the_fifty_worlds_with_the_benchmarks_rules(flown, tmp_path):
    with pytest.raises(SystemExit):
        main(["montecarlo", "--benchmark", "barn", "--planners", "vfh-plus",
              "--db", str(tmp_path / "barn.db")])
    experiment = flown[0]
    assert [t.world for t in experiment.tasks] == [f"barn-{6 * i}" for i in range(50)]
    assert experiment.config.sim.goal_tolerance_m == 1.0
    assert experiment.config.sim.time_limit_s == 100.0


def test_explicit_limits_override_the_rules(flown, tmp_path):
    with pytest.raises(SystemExit):
        main(["montecarlo", "--benchmark", "barn", "--planners", "vfh-plus",
              "--goal-tolerance", "0.5", "--time-limit", "30", "--db", str(tmp_path / "b.db")])
    assert flown[0].config.sim.goal_tolerance_m == 0.5
    assert flown[0].config.sim.time_limit_s == 30.0


def test_unknown_benchmark_is_refused(capsys):
    assert main(["montecarlo", "--benchmark", "barnn"]) == 2
    assert "invalid choice: 'barnn'" in capsys.readouterr().err
