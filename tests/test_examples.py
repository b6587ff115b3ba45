"""Every script of examples/ runs with fast settings and writes what it says."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FAST = {
    "fly_and_plot.py": ["--world", "room", "--time-limit", "2"],
    "compare_on_ros_map.py": ["--time-limit", "2", "--planners", "vfh", "vfh-star"],
    "montecarlo_dask.py": ["--world", "course-b", "--runs", "1", "--workers", "1",
                           "--time-limit", "2"],
    "gym_vfh_star.py": ["--time-limit", "2"],
    "read_mcap.py": ["--time-limit", "2"],
}


def test_every_example_is_tested():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(FAST)


@pytest.mark.parametrize("script", sorted(FAST))
def test_example_runs(script, tmp_path):
    argv = [sys.executable, str(EXAMPLES / script), *FAST[script]]
    if "--out" in (EXAMPLES / script).read_text():
        argv += ["--out", str(tmp_path)]
    env = os.environ | {"MPLBACKEND": "Agg"}
    done = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("Traceback") == 0
    for line in done.stdout.splitlines():
        if line.startswith("wrote "):
            assert Path(line.removeprefix("wrote ")).is_file()
    expected = {"fly_and_plot.py": "room · vfh-star", "compare_on_ros_map.py": "vfh-star",
                "montecarlo_dask.py": "episodes on Dask (local)",
                "gym_vfh_star.py": "VFH*:", "read_mcap.py": "/sonar/pan/range"}
    assert expected[script] in done.stdout
    if script not in ("montecarlo_dask.py", "gym_vfh_star.py"):       # they draw nothing
        assert any(p.suffix == ".png" for p in tmp_path.iterdir())
