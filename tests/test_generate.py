"""Generated indoor worlds (``world.generate``, ``evaluation.indoor``, ``sonarnav worlds
generate``): the same seed gives the same bytes, doors measured on the grid are 0.9–1.5 m,
every task is reachable for the vehicle by an independent check, the maps load back, and
the command refuses bad input in one line."""

import math

import numpy as np
import pytest
from scipy import ndimage

from sonarnav.cli import main
from sonarnav.config import Config
from sonarnav.evaluation.indoor import MIN_DETOUR, generate_suite
from sonarnav.evaluation.tasks import read_tasks_csv
from sonarnav.world import load_world
from sonarnav.world.generate import FAMILIES, generate_world

CONFIG = Config()
RADIUS = CONFIG.vehicle.radius_m
SEED, COUNT, TASKS = 11, 2, 4
THIN_WALL_M = 0.25          # walls of generated worlds are 0.1–0.2 m; furniture is thicker


def _generate(out, *more):
    return main(["worlds", "generate", "--family", *FAMILIES, "--seed", str(SEED),
                 "--count", str(COUNT), "--tasks-per-world", str(TASKS), "--out", str(out),
                 *more])


@pytest.fixture(scope="module")
def suite(tmp_path_factory):
    out = tmp_path_factory.mktemp("suite") / "worlds"
    assert _generate(out) == 0
    return out


# --------------------------------------------------------------------------- measuring

def door_widths(occupied: np.ndarray, resolution_m: float) -> list[float]:
    """Widths (m) of the gaps in thin walls: runs of free cells along a row (and, on the
    transposed grid, a column) whose two end cells belong to a wall at most
    ``THIN_WALL_M`` thick across the run. A gap between thick walls (a corridor meeting a
    wall, the rock of a corridor network) is no door and not counted."""
    widths = []
    across = np.array([[0, 1, 0], [0, 1, 0], [0, 1, 0]], dtype=bool)
    for grid in (occupied, occupied.T):
        labels, _ = ndimage.label(grid, structure=across)
        thick = np.bincount(labels.ravel())[labels] * resolution_m
        thin = grid & (thick <= THIN_WALL_M + 1e-9)
        for r in range(grid.shape[0]):
            step = np.diff(grid[r].astype(np.int8))
            first_free = np.flatnonzero(step == -1) + 1        # a free run starts here ...
            last_free = np.flatnonzero(step == 1)              # ... or ends here
            last_free = last_free[last_free >= (first_free[0] if first_free.size else 0)]
            for a, b in zip(first_free, last_free, strict=False):
                if thin[r, a - 1] and thin[r, b + 1]:
                    widths.append((b - a + 1) * resolution_m)
    return widths


def test_door_widths_measures_a_gap_in_a_thin_wall_and_not_one_between_thick_walls():
    occupied = np.zeros((60, 80), dtype=bool)
    occupied[30:33, 5:75] = True           # a 0.15 m wall ...
    occupied[30:33, 20:40] = False         # ... with a 1.0 m door
    occupied[10:20, 10:30] = True          # two 0.5 m thick blocks 1.5 m apart
    occupied[10:20, 60:70] = True
    occupied[10:20, 30:60] = False
    assert door_widths(occupied, 0.05) == pytest.approx([1.0] * 3)


@pytest.mark.parametrize("family", ["office", "corridor"])
def test_doors_measured_on_the_grid_are_0_9_to_1_5_m_wide(family):
    widths = []
    for seed in range(3):
        world = generate_world(family, np.random.default_rng(seed), radius_m=RADIUS)
        found = door_widths(world.occupied, world.geometry.resolution)
        assert found, f"{family} seed {seed}: no door found"
        widths += found
    assert min(widths) >= 0.9 - 1e-9 and max(widths) <= 1.5 + 1e-9
    assert len({round(w, 2) for w in widths}) >= 3      # drawn, not one fixed width


@pytest.mark.parametrize("family", FAMILIES)
def test_a_seed_gives_the_same_world_and_the_map_is_closed(family):
    a = generate_world(family, np.random.default_rng(5), radius_m=RADIUS).occupied
    b = generate_world(family, np.random.default_rng(5), radius_m=RADIUS).occupied
    c = generate_world(family, np.random.default_rng(6), radius_m=RADIUS).occupied
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a[0].all() and a[-1].all() and a[:, 0].all() and a[:, -1].all()
    assert 0.02 < a.mean() < 0.8


def test_clutter_has_thin_posts_and_chair_or_table_legs():
    world = generate_world("clutter", np.random.default_rng(3), radius_m=RADIUS)
    inner = world.occupied[5:-5, 5:-5]
    labels, _ = ndimage.label(inner, structure=np.ones((3, 3), dtype=bool))
    sizes = np.bincount(labels.ravel())[1:] * world.geometry.resolution ** 2
    assert (sizes <= 0.15 ** 2 + 1e-9).sum() >= 20        # legs and posts, ≤ 0.15 m across
    assert (sizes >= 0.3 ** 2).sum() >= 3                 # boxes


# --------------------------------------------------------------------------- the suite

def test_the_same_seed_writes_the_same_bytes(suite, tmp_path):
    again = tmp_path / "again"
    assert _generate(again, "--no-sheet") == 0
    names = sorted(p.name for p in again.iterdir())
    assert names == sorted(p.name for p in suite.iterdir() if p.name != "worlds.png")
    for name in names:
        assert (again / name).read_bytes() == (suite / name).read_bytes(), name
    other = tmp_path / "other"
    assert main(["worlds", "generate", "--family", "office", "--seed", str(SEED + 1),
                 "--out", str(other), "--no-sheet"]) == 0
    assert ((other / f"office-{SEED + 1}-000.pgm").read_bytes()
            != (suite / f"office-{SEED}-000.pgm").read_bytes())


def test_maps_load_back_as_the_generated_worlds(suite):
    first = next(generate_suite(["office"], SEED, 1, CONFIG, tasks_per_world=TASKS))
    loaded = load_world(suite / first.map_name)
    assert loaded.geometry == first.world.geometry
    assert np.array_equal(loaded.occupied, first.world.occupied)
    assert loaded.geometry.resolution == 0.05


def test_tasks_csv_has_every_world_and_the_extra_columns(suite):
    tasks = read_tasks_csv(suite / "tasks.csv")
    assert len(tasks) == len(FAMILIES) * COUNT * TASKS
    assert {t.extra["family"] for t in tasks} == set(FAMILIES)
    assert {t.label for t in tasks} == {f"{f}-{SEED}-{k:03d}" for f in FAMILIES
                                        for k in range(COUNT)}
    for t in tasks:
        straight = math.dist(t.start.xy, t.goal)
        assert t.extra["detour"] == pytest.approx(t.extra["path_m"] / straight, abs=2e-3)
        assert t.extra["path_m"] >= straight - 1e-3 and t.extra["away_m"] >= 0
    for label in {t.label for t in tasks}:
        mine = [t for t in tasks if t.label == label]
        assert sum(t.extra["detour"] >= MIN_DETOUR for t in mine) >= TASKS // 2
    assert any(t.extra["away_m"] > 0.5 for t in tasks)    # some first move away
    assert (suite / "worlds.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_task_is_reachable_and_clear_by_an_independent_check(suite):
    needed = CONFIG.r_obs_m + 0.2
    tasks = read_tasks_csv(suite / "tasks.csv")
    for label in {t.label for t in tasks}:
        world = load_world(suite / f"{label}.yaml")
        res = world.geometry.resolution
        padded = np.pad(world.occupied, 1, constant_values=True)    # outside is solid
        centre_m = ndimage.distance_transform_edt(~padded)[1:-1, 1:-1] * res
        # centre distance less half a cell diagonal: a lower bound on the clearance
        fits = centre_m - res / math.sqrt(2) > RADIUS
        labels, _ = ndimage.label(fits, structure=np.ones((3, 3), dtype=bool))
        for t in (t for t in tasks if t.label == label):
            (sx, sy), (gx, gy) = (world.geometry.world_to_cell(*p) for p in (t.start.xy, t.goal))
            assert labels[sy, sx] and labels[sy, sx] == labels[gy, gx], t.task_id
            assert centre_m[sy, sx] >= needed and centre_m[gy, gx] >= needed, t.task_id


# --------------------------------------------------------------------------- refusals

@pytest.mark.parametrize(("argv", "message"), [
    (["--family", "kitchen"], "--family 'kitchen' is not a world family"),
    (["--family", "office", "--count", "0"], "--count must be in [1, 500], got 0"),
    (["--family", "office", "--count", "100000"], "--count must be in [1, 500], got 100000"),
    (["--family", "office", "--tasks-per-world", "0"], "--tasks-per-world must be in [1, 100]"),
    (["--family", "office", "--detour-share", "1.5"], "--detour-share must be in [0, 1]"),
    (["--family", "office", "--seed", "-1"], "--seed must be >= 0"),
])
def test_bad_arguments_are_one_line_errors_and_write_nothing(argv, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["worlds", "generate", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_an_out_folder_with_tasks_or_a_file_is_refused(suite, tmp_path, capsys):
    before = (suite / "tasks.csv").read_bytes()
    assert main(["worlds", "generate", "--family", "office", "--out", str(suite)]) == 2
    assert "already holds a tasks.csv" in capsys.readouterr().err
    assert (suite / "tasks.csv").read_bytes() == before
    a_file = tmp_path / "f.txt"
    a_file.write_text("x")
    assert main(["worlds", "generate", "--family", "office", "--out", str(a_file)]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err
