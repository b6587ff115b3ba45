"""Figure of the recovery from a stall (docs/planners/vfh-star-global.md):
docs/images/recovery_barn-138.png — ``vfh-star-global`` in BARN world 138 with the
benchmark's seed, without the recovery (``recovery.stall_s=0``: it holds still beside
the smeared posts until the no-progress rule ends the flight) and with it (it backs off
along its trace, turns, marks the place tried and gets through), on the map the vehicle
built, with where each recovery began and the stretches it backed up.

    python docs/scripts/plot_recovery.py [--out docs/images/recovery_barn-138.png]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from matplotlib.figure import Figure

from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.geometry import Pose
from sonarnav.planning.recovery import BACKUP
from sonarnav.plotting.flight import draw_certainty, draw_goal, draw_path, draw_world

WORLD, SEED = "barn-138", 621309687319460732    # the seed --benchmark barn gives it
START, GOAL = Pose(-2.25, 3.0, math.pi / 2), (-2.25, 13.0)


def fly(*overrides: str):
    config = Config().with_overrides(["sim.goal_tolerance_m=1", "sim.time_limit_s=100",
                                      *overrides])
    episode = run_episode(load_world(WORLD), make_planner("vfh-star-global", config), config,
                          np.random.default_rng(SEED), start=START, goal=GOAL, record=True)
    return episode, config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/images/recovery_barn-138.png")
    args = parser.parse_args()
    fig = Figure(figsize=(10.0, 6.4), layout="constrained")
    axes = fig.subplots(1, 3, sharex=True, sharey=True)
    world = load_world(WORLD)
    draw_world(axes[0], world)
    axes[0].set_title(f"{WORLD}: the truth\n(0.15 m posts)", fontsize=9)
    for ax, (label, overrides) in zip(axes[1:], (("without recovery", ("recovery.stall_s=0",)),
                                                 ("with recovery (default)", ())),
                                      strict=True):
        episode, config = fly(*overrides)
        trace = episode.trace
        n = episode.stats.recoveries
        draw_certainty(ax, trace.snapshots[-1].counts, episode.grid.geometry,
                       episode.grid.config,
                       title=f"{label}:\n{episode.outcome} after {episode.time_s:.0f} s, "
                             f"{n} recover{'y' if n == 1 else 'ies'}\n(the vehicle's map)")
        ax.title.set_fontsize(9)
        draw_path(ax, trace, colour="tab:blue", label="path")
        draw_goal(ax, GOAL, config.sim.goal_tolerance_m)
        backing = [d for d in trace.decisions if d.decision.record.recovery == BACKUP]
        if backing:
            ax.plot([d.pose.x for d in backing], [d.pose.y for d in backing], ".",
                    color="tab:orange", ms=4, label="backing up")
        begun = [d for d in trace.decisions if d.decision.recovery]
        if begun:
            ax.plot([d.pose.x for d in begun], [d.pose.y for d in begun], "X",
                    color="tab:red", ms=9, label="stalled: recovery begins")
        ax.legend(loc="lower center", fontsize=7)
    x0, x1, y0, y1 = world.geometry.extent
    for ax in axes:
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    fig.savefig(args.out, dpi=100)
    print(args.out)


if __name__ == "__main__":
    main()
