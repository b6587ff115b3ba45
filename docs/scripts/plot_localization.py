"""Figures of flying on an estimated pose (docs/concepts/localization.md):

* docs/images/localization_ate.png — the position error of the on-board estimate over a
  5-minute out-and-back patrol between course-b's start and goal, for dead reckoning,
  nn-correction and the particle filter (optical-flow odometry, same seed), and below it
  the relative pose error over each metre flown (``sim.metrics.relative_pose_error``);
* docs/images/localization_maps.png — the maps the vehicle built on its dead-reckoned and
  on its corrected pose, beside the truth, with the true and the believed paths.

    python docs/scripts/plot_localization.py [--seconds 300] [--seed 0]

The patrol turns at each end when the vehicle believes it has arrived (within 0.4 m), as
a patrolling vehicle must; a collision ends it.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from matplotlib.figure import Figure

from sonarnav import Config, load_world, make_planner
from sonarnav.plotting.flight import draw_certainty, draw_world
from sonarnav.sim.conditions import standard_conditions
from sonarnav.sim.metrics import relative_pose_error
from sonarnav.sim.recorders import TraceRecorder
from sonarnav.sim.simulator import Simulator

METHODS = {"dead-reckoning": "tab:red", "nn-correction": "tab:blue",
           "particle-filter": "tab:green"}
TURN_M = 0.4


def patrol(method: str, seconds: float, seed: int, world_name: str = "course-b",
           planner: str = "vfh-star-global", overrides: tuple[str, ...] = ()):
    """Fly out and back for ``seconds`` (``overrides``: more ``--set`` items); returns
    (times, errors, trace, grid, outcome)."""
    config = Config().with_overrides([f"localization.method={method}",
                                      f"sim.time_limit_s={seconds}", *overrides])
    world = load_world(world_name)
    recorder = TraceRecorder(world, world.start, world.goal, config.vehicle.altitude_m,
                             snapshot_every=10**9)
    # a patrol has no goal to reach or be trapped short of: it ends with a collision or
    # at the time limit, and turns where it believes an end is
    ends = [c for c in standard_conditions(world, config)
            if c.outcome in ("collision", "timeout")]
    sim = Simulator(world, make_planner(planner, config), config, recorders=[recorder],
                    conditions=ends)
    sim.reset(np.random.default_rng(seed))
    turns = [world.goal, (world.start.x, world.start.y)]
    legs = 0
    while (outcome := sim.step()) is None:
        believed = sim.autopilot.state
        if math.dist((believed.x, believed.y), sim.autopilot.goal) < TURN_M:
            legs += 1
            turn = turns[legs % 2]
            sim.autopilot.goal = (float(turn[0]), float(turn[1]))
    trace = recorder.trace
    errors = np.hypot(trace.est_x - trace.x, trace.est_y - trace.y)
    ended = f"{seconds / 60:.0f} min" if outcome == "timeout" else f"{outcome} at {sim.t_s:.0f} s"
    return trace.t, errors, trace, sim.grid, f"{ended}, {legs} legs"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=300.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    flights = {m: patrol(m, args.seconds, args.seed) for m in METHODS}

    fig = Figure(figsize=(9, 6.6), layout="constrained")
    ax, below = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    summary = {}
    for method, (t, errors, trace, _, outcome) in flights.items():
        rms = math.sqrt(float(np.mean(errors ** 2)))
        ax.plot(t, errors, color=METHODS[method], lw=1.2,
                label=f"{method}: RMS {rms:.2f} m, max {errors.max():.2f} m ({outcome})")
        rpe = relative_pose_error(trace, 1.0)
        seen = np.isfinite(rpe)
        rpe_rms = math.sqrt(float(np.mean(rpe[seen] ** 2)))
        below.plot(t[seen], rpe[seen], color=METHODS[method], lw=0.7,
                   label=f"{method}: RMS {rpe_rms:.3f} m per metre")
        summary[method] = {"ate_rmse_m": round(rms, 3), "ate_max_m": round(float(errors.max()), 3),
                           "rpe_1m_rmse_m": round(rpe_rms, 3),
                           "rpe_1m_p95_m": round(float(np.percentile(rpe[seen], 95)), 3),
                           "flight": outcome}
    ax.set_ylabel("position error of the estimate (m)")
    ax.set_title("course-b, out and back, vfh-star-global, optical-flow odometry")
    below.set_xlabel("time (s)")
    below.set_ylabel("relative pose error,\nover the next 1 m (m)")
    for a in (ax, below):
        a.grid(alpha=0.3)
        a.legend(loc="upper left", fontsize=8)
    fig.savefig("docs/images/localization_ate.png", dpi=110)
    print(summary)

    fig = Figure(figsize=(13, 4.8), layout="constrained")
    axes = fig.subplots(1, 3)
    trace = flights["nn-correction"][2]
    draw_world(axes[0], trace.world)
    axes[0].set_title("truth")
    x0, x1, y0, y1 = trace.world.geometry.extent
    for ax, method in zip(axes[1:], ("dead-reckoning", "nn-correction"), strict=True):
        _, errors, trace, grid, outcome = flights[method]
        draw_certainty(ax, grid.counts, grid.geometry, grid.config,
                       title=f"map built on the {method} pose\n({outcome})")
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.plot(trace.x, trace.y, color="tab:brown", lw=0.6, alpha=0.7, label="true path")
        ax.plot(trace.est_x, trace.est_y, color="tab:cyan", lw=0.6, ls="--",
                label="believed path")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8)
    fig.savefig("docs/images/localization_maps.png", dpi=110)


if __name__ == "__main__":
    main()
