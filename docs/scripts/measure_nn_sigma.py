"""How much `nn-correction` should trust a match: `localization.sigma_m` swept on a set of
one-way flights and on 5-minute patrols (docs/concepts/localization.md).

One-way: `vfh-star-global` on a tasks CSV (e.g. generated offices that no reported table
uses) under `nn-correction` for each σ, and under dead reckoning, through
`sonarnav montecarlo --resume` (one DB per run in OUT). Patrols: course-b out and back
for 5 minutes (`plot_localization.patrol`), seeds 0..N-1. Prints a markdown table.

    sonarnav worlds generate --family office corridor --seed 4242 --count 4 --out tune
    python docs/scripts/measure_nn_sigma.py --tasks tune/tasks.csv --out tune
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from plot_localization import patrol  # a script beside this one

PLANNER = "vfh-star-global"


def one_way(tasks: str, out: str, name: str, overrides: list[str]) -> dict:
    """The Monte Carlo summary of ``PLANNER`` on ``tasks`` with ``overrides``."""
    command = ["sonarnav", "montecarlo", "--tasks", tasks, "--planners", PLANNER,
               "--db", f"{out}/{name}.db", "--workers", "2", "--resume", "--json",
               "--set", *overrides]
    print(" ".join(command), file=sys.stderr, flush=True)
    done = subprocess.run(command, check=True, capture_output=True, text=True)
    return json.loads(done.stdout)["planners"][PLANNER]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", required=True, help="the one-way flights (tasks CSV)")
    parser.add_argument("--out", default="out", help="folder of the results DBs (out)")
    parser.add_argument("--sigmas", type=float, nargs="+",
                        default=[0.05, 0.1, 0.15, 0.2, 0.3])
    parser.add_argument("--patrols", type=int, default=5, help="patrol seeds (5)")
    args = parser.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    # (label, DB name, estimator, its further --set items)
    rows = [("dead-reckoning", "sigma-dr", "dead-reckoning", ())]
    rows += [(f"nn-correction, σ = {s:g} m", f"sigma-{s}", "nn-correction",
              (f"localization.sigma_m={s}",)) for s in args.sigmas]
    print("| estimator | reached | collisions | ATE mean · median (m) | patrols: "
          "5 min flown | patrol ATE RMS, mean · worst (m) | patrol max error (m) |")
    print("|---|---|---|---|---|---|---|")
    for label, name, method, overrides in rows:
        s = one_way(args.tasks, args.out, name, [f"localization.method={method}", *overrides])
        rms, worst, flown = [], 0.0, 0
        for seed in range(args.patrols):
            _, errors, _, _, outcome = patrol(method, 300.0, seed, overrides=overrides)
            rms.append(math.sqrt(float(np.mean(errors ** 2))))
            worst = max(worst, float(errors.max()))
            flown += outcome.startswith("5 min")
        print(f"| {label} | {s['successes']}/{s['episodes']} | {s['collisions']} | "
              f"{s['ate_rmse_m_mean']:.3f} · {s['ate_rmse_m_median']:.3f} | "
              f"{flown}/{args.patrols} | {np.mean(rms):.2f} · {max(rms):.2f} | "
              f"{worst:.2f} |", flush=True)


if __name__ == "__main__":
    main()
