#!/usr/bin/env bash
# Regenerates every figure of the documentation into docs/images (run from the repository root
# after `python -m pip install '.[record]'`). The Table 5.1 run takes a few minutes on 2 cores.
set -euo pipefail
out=docs/images
mkdir -p "$out"
sonarnav fly --world fig3-1 --out "$out" --record out/recording_fig3-1.mcap \
    --animate "$out/flight_fig3-1_vfh-star.gif"          # needs sonarnav[record]
python examples/read_mcap.py out/recording_fig3-1.mcap --out "$out"
sonarnav compare --world long-wall --planners vfh vfh-star --out "$out"
sonarnav compare --world tests/data/dead_end.yaml --planners vfh-star vfh-star-global --seed 1 \
    --out "$out"
sonarnav fly --world tests/data/dead_end.yaml --planner vfh-star-global --seed 1 --inspect 30 \
    --out "$out" && rm "$out/flight_dead_end_vfh-star-global.png"
sonarnav fly --world perpendicular-wall --planner vfh-star --inspect 20 --out "$out"
sonarnav survey --set sonar.p_spurious=0.05 --out "$out"
rm -rf out/indoor
sonarnav worlds generate --family office corridor clutter --seed 2029 --out out/indoor
cp out/indoor/worlds.png "$out/indoor_worlds.png"
sonarnav reproduce --out reproduce
cp reproduce/default/paths.png "$out/reproduce_paths.png"
cp reproduce/default/success.png "$out/reproduce_success.png"
python docs/scripts/plot_grid_models.py                        # grid.model: voting vs carving
