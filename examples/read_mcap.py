"""Read an MCAP recording back: topics, schemas and message counts, a few values, and a
Foxglove-like figure drawn from the file alone.

    sonarnav fly --world fig3-1 --record flight.mcap
    python examples/read_mcap.py flight.mcap --out out

Without a file it first records a short flight into a temporary folder. Needs
``pip install 'sonarnav[record]'``.
"""

import argparse
import collections
import tempfile
from pathlib import Path

import numpy as np

from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.plotting import save_figure
from sonarnav.plotting.recording import recording_figure
from sonarnav.recording.mcap_recorder import (
    McapRecorder,
    grid_from_message,
    read_recording,
    recording_metadata,
)


def record(path: Path, time_limit_s: float) -> Path:
    """Fly VFH* through fig3-1 and record it to ``path``."""
    config = Config().with_overrides([f"sim.time_limit_s={time_limit_s}"])
    world = load_world("fig3-1")
    recorder = McapRecorder(path, world, world.goal, config, metadata={"planner": "vfh-star"})
    run_episode(world, make_planner("vfh-star", config), config, np.random.default_rng(0),
                record=False, recorders=[recorder])
    return path


def summary(path: Path) -> None:
    """Print what the recording holds."""
    counts = collections.Counter((m.topic, m.schema) for m in read_recording(path))
    print(f"{path}: {sum(counts.values())} messages")
    for (topic, schema), n in sorted(counts.items()):
        print(f"  {topic:24} {schema:26} {n:6d}")
    metadata = recording_metadata(path)
    print(f"world {metadata['world']}, planner {metadata.get('planner', '?')}, "
          f"outcome {metadata['outcome']}")
    grids = list(read_recording(path, topics=["/map/certainty"]))
    counts_grid, geometry = grid_from_message(grids[-1].message, "certainty")
    occupied = int((counts_grid >= Config().grid.threshold).sum())
    print(f"final certainty grid at t = {grids[-1].t_s:.2f} s: {geometry.width} × "
          f"{geometry.height} cells of {geometry.resolution} m, {occupied} occupied")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mcap", nargs="?", help="recording (default: record a short flight)")
    parser.add_argument("--time-limit", type=float, default=10.0,
                        help="length of the flight recorded without a file (s)")
    parser.add_argument("--out", default="out", help="folder for the figure")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.mcap) if args.mcap else record(Path(tmp) / "flight.mcap",
                                                         args.time_limit)
        summary(path)
        figure = save_figure(recording_figure(path), Path(args.out) / f"{path.stem}.png",
                             dpi=90)
    print(f"wrote {figure}")


if __name__ == "__main__":
    main()
