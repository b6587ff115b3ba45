"""check_planner over every registered planner, and planted faults it must catch."""

import math

import pytest

from sonarnav.planning import (
    Decision,
    PlannerCheckError,
    check_planner,
    planner_names,
    register,
    unregister,
)
from sonarnav.types import Command
from sonarnav.world import load_world


@pytest.mark.parametrize("name", planner_names())
def test_every_registered_planner_keeps_the_contract(name):
    check_planner(name)


class _Straight:
    """Heads at the goal at 1 m/s: keeps the contract."""

    def __init__(self, config):
        self.config = config

    def reset(self, rng):
        pass

    def decide(self, observation):
        heading = observation.pose.bearing_to(observation.goal)
        return Decision(Command(heading, 1.0), direction=heading)


class _NaN(_Straight):
    def decide(self, observation):
        return Decision(Command(math.nan, 1.0))


class _TooFast(_Straight):
    def decide(self, observation):
        return Decision(Command(0.0, 99.0))


class _Sticky(_Straight):
    """Keeps a counter that reset does not clear."""

    calls = 0

    def decide(self, observation):
        type(self).calls += 1
        return Decision(Command(0.0, min(type(self).calls / 100, 1.0)))


class _Scribbler(_Straight):
    def decide(self, observation):
        observation.grid.counts[0, 0] += 1
        return super().decide(observation)


class _Cheat(_Straight):
    world = load_world("fig3-1")

    def decide(self, observation):
        self.world.clearance(*observation.pose.xy)
        return super().decide(observation)


@pytest.fixture
def registered():
    names = []

    def add(name, cls):
        register(name)(cls)
        names.append(name)

    yield add
    for name in names:
        unregister(name)


def test_a_contract_keeping_planner_passes(registered):
    registered("test-straight", _Straight)
    check_planner("test-straight")


@pytest.mark.parametrize(("cls", "message"), [
    (_NaN, r"heading nan is not a finite angle"),
    (_TooFast, r"speed 99.0 is not in \[0, 1.524\] m/s"),
    (_Sticky, r"reset\(rng\) does not clear"),
    (_Scribbler, r"decide changed the certainty grid"),
    (_Cheat, r"read World.clearance: planners must not see the truth world"),
])
def test_planted_faults_are_caught(registered, cls, message):
    registered("test-faulty", cls)
    with pytest.raises(PlannerCheckError, match=message):
        check_planner("test-faulty")


def test_registering_a_name_twice_is_refused(registered):
    with pytest.raises(ValueError, match="'vfh' is registered already"):
        register("vfh")(_Straight)
    with pytest.raises(ValueError, match=r"'vfh\*' is registered already"):
        register("test-new", aliases=("vfh*",))(_Straight)
    assert "test-new" not in planner_names()
