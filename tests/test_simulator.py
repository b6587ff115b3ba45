"""The steppable Simulator: reset/step, composed end conditions, the recorder calls."""

import numpy as np
import pytest

from sonarnav.config import Config
from sonarnav.planning import make_planner
from sonarnav.sim import GoalReached, Simulator, TimeLimit, run_episode
from sonarnav.sim.episode import TIMING_FIELDS
from sonarnav.world import load_world


class Counting:
    """A recorder that counts what it is told."""

    def __init__(self):
        self.ticks, self.readings, self.decisions, self.closed = [], 0, [], []

    def on_tick(self, tick, t_s, state, belief, grid):
        self.ticks.append(tick)

    def on_reading(self, reading):
        self.readings += 1

    def on_decision(self, record):
        self.decisions.append(record.t_s)

    def close(self, outcome):
        self.closed.append(outcome)


def test_stepping_by_hand_is_run_episode():
    world, config = load_world("perpendicular-wall"), Config()
    simulator = Simulator(world, make_planner("vfh-star", config), config)
    with pytest.raises(RuntimeError, match=r"call reset\(rng, start, goal\) first"):
        simulator.step()
    simulator.reset(np.random.default_rng(3))
    steps = 0
    while simulator.step() is None:
        steps += 1
    by_hand = simulator.episode()
    with pytest.raises(RuntimeError, match="the episode has ended"):
        simulator.step()
    again = run_episode(world, make_planner("vfh-star", config), config,
                        np.random.default_rng(3), record=False)
    assert ({k: v for k, v in by_hand.stats.row().items() if k not in TIMING_FIELDS}
            == {k: v for k, v in again.stats.row().items() if k not in TIMING_FIELDS})
    assert steps + 1 == round(by_hand.time_s / config.sim.physics_dt_s)


def test_end_conditions_compose_and_recorders_hear_every_tick():
    world, config = load_world("fig3-1"), Config()
    recorder = Counting()
    # no collision or progress check: the first of goal / 50 ticks ends it
    simulator = Simulator(world, make_planner("vfh", config), config, recorders=[recorder],
                          conditions=[GoalReached(0.3), TimeLimit(50)])
    simulator.reset(np.random.default_rng(0))
    outcome = None
    while outcome is None:
        outcome = simulator.step()
    assert outcome == "timeout" and simulator.tick == 50
    assert recorder.ticks == [*range(50), 50]          # every tick, then the final state
    assert recorder.decisions == pytest.approx([0.0, 0.2, 0.4])   # 5 Hz over 0.5 s
    assert recorder.readings == 2 * 10                  # forward and pan, every 50 ms
    assert recorder.closed == ["timeout"]
    assert simulator.episode().steps == 3
