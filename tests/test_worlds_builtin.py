"""Built-in worlds and ``load_world``: every world loads, is flyable, and fits its story."""

import csv
import math
from importlib import resources

import numpy as np
import pytest
from scipy import ndimage

from sonarnav.geometry import GridGeometry
from sonarnav.world.builtin import BUILTIN, list_worlds, load_world
from sonarnav.world.mapio import occupancy_to_pixels, write_ros_map

VEHICLE_RADIUS_M = 0.27
INFLATION_M = 0.3
MIN_CLEARANCE_M = 0.6
WINDOW_HALF_M = 33 * 0.15 / 2       # planner active window, 33 cells of 0.15 m

KINDS = {"fig3-1": "demo", "unstructured": "scenario", "room": "scenario",
         "three-walls": "scenario", "close-quarters": "scenario",
         "perpendicular-wall": "scenario", "long-wall": "scenario", "course-a": "course",
         "course-b": "course", "course-c": "course", "course-d": "course"}


def disc(radius_cells: int) -> np.ndarray:
    r = np.arange(-radius_cells, radius_cells + 1)
    return r[:, None] ** 2 + r[None, :] ** 2 <= radius_cells**2


def connected(world, start, goal, inflation_m: float) -> bool:
    """Start and goal in one component of free space after inflating obstacles."""
    cells = round(inflation_m / world.geometry.resolution)
    solid = np.pad(world.occupied, 1, constant_values=True)        # outside is solid
    inflated = ndimage.binary_dilation(solid, structure=disc(cells))[1:-1, 1:-1]
    labels, _ = ndimage.label(~inflated)
    a = labels[world.geometry.world_to_cell(*start)[::-1]]
    b = labels[world.geometry.world_to_cell(*goal)[::-1]]
    return bool(a and a == b)


@pytest.fixture(scope="module", params=BUILTIN)
def world(request):
    return load_world(request.param)


def test_list_worlds_matches_the_files():
    infos = [i for i in list_worlds() if i.kind != "barn"]
    assert [i.name for i in infos] == list(BUILTIN)
    assert {i.name: i.kind for i in infos} == KINDS
    shipped = {p.name[:-5] for p in resources.files("sonarnav.world").joinpath("data").iterdir()
               if p.name.endswith(".yaml")}
    assert shipped == set(BUILTIN)
    for info in infos:
        assert info.description and info.start is not None and info.goal is not None


def test_world_loads_with_free_start_and_goal(world):
    assert world.kind == KINDS[world.name]
    assert world.geometry.resolution == 0.05
    assert world.start is not None and world.goal is not None
    assert world.clearance(*world.start.xy) >= MIN_CLEARANCE_M
    assert world.clearance(*world.goal) >= MIN_CLEARANCE_M
    assert not world.collides(world.start, world.start, VEHICLE_RADIUS_M)
    assert world.start.distance_to(world.goal) > 5.0


def test_goal_reachable_on_the_grid_inflated_by_0_3_m(world):
    assert connected(world, world.start.xy, world.goal, INFLATION_M)


def test_no_free_region_is_cut_off_by_a_passage_under_1_3_m(world):
    # Free space where a 1.3 m disc fits is one region holding > 99 % of those cells,
    # and the goal is in it (so Monte Carlo tasks sampled there are all solvable).
    labels, _ = ndimage.label(world.clearance_field >= 0.65)
    sizes = np.bincount(labels.ravel())[1:]
    assert sizes.max() > 0.99 * sizes.sum()
    goal_label = labels[world.geometry.world_to_cell(*world.goal)[::-1]]
    assert sizes[goal_label - 1] == sizes.max()


def test_courses_are_15_to_25_m_a_side():
    for info in list_worlds():
        if info.kind == "course":
            assert all(15.0 <= side <= 25.0 for side in info.size_m), info


def test_three_walls_left_gap_is_too_narrow_for_the_vehicle():
    world = load_world("three-walls")
    across_gap = world.clearance(np.linspace(3.0, 4.5, 61), 8.0)    # along the wall line
    assert 0.2 < across_gap.max() < VEHICLE_RADIUS_M              # a gap, but too narrow
    assert world.clearance(12.3, 8.0) > 1.5                        # the right side: 3.4 m


def test_perpendicular_wall_is_mirror_symmetric_about_the_path():
    world = load_world("perpendicular-wall")
    np.testing.assert_array_equal(world.occupied, world.occupied[:, ::-1])
    x_mid = 0.5 * (world.bounds[0] + world.bounds[2])
    assert world.start.x == world.goal[0] == x_mid
    assert world.start.yaw == pytest.approx(math.pi / 2)
    assert world.collides(world.start, world.goal, 0.0)           # the wall is in the way


def test_long_wall_openings_are_beyond_twice_the_active_window_radius():
    world = load_world("long-wall")
    g = world.geometry
    row = g.world_to_cell(0.0, 6.0)[1]                             # the wall's row
    free_x, _ = g.cell_to_world(np.flatnonzero(~world.occupied[row]), row)
    meet_x = 0.5 * (world.start.x + world.goal[0])
    assert np.abs(free_x - meet_x).min() > 2 * WINDOW_HALF_M       # > 4.95 m away
    assert connected(world, world.start.xy, world.goal, INFLATION_M)


def test_close_quarters_starts_very_close_to_an_obstacle_in_the_north_east():
    world = load_world("close-quarters")
    _, _, x_max, y_max = world.bounds
    assert world.start.x > 0.75 * x_max and world.start.y > 0.75 * y_max
    assert MIN_CLEARANCE_M <= world.clearance(*world.start.xy) < 0.8
    ahead = (world.start.x + 1.0 * math.cos(world.start.yaw),
             world.start.y + 1.0 * math.sin(world.start.yaw))
    assert world.collides(world.start, ahead, VEHICLE_RADIUS_M)   # heading at it


def test_unknown_name_lists_the_accepted_names():
    with pytest.raises(ValueError, match=r"'course-e'.*built-in: fig3-1, .*course-d"):
        load_world("course-e")


def test_load_ascii_map(tmp_path):
    path = tmp_path / "tiny.txt"
    path.write_text("#####\n#...#\n#####\n")
    world = load_world(path)
    assert world.name == "tiny" and world.kind == "map"
    assert world.geometry == GridGeometry(0.0, 0.0, 0.05, 5, 3)
    assert world.clearance(0.125, 0.075) == pytest.approx(0.025)


def test_load_ros_map_yaml(tmp_path):
    occupancy = np.zeros((4, 6), dtype=np.int8)
    occupancy[0, 0] = 100
    occupancy[3, 5] = -1
    path = write_ros_map(tmp_path / "office.yaml", occupancy_to_pixels(occupancy),
                         GridGeometry(1.0, 2.0, 0.5, 6, 4))
    world = load_world(str(path))
    assert world.name == "office" and world.bounds == (1.0, 2.0, 4.0, 4.0)
    assert world.occupied[0, 0] and world.occupied[3, 5]            # unknown is solid
    assert world.occupied.sum() == 2


def test_load_world_rejects_other_file_types(tmp_path):
    path = tmp_path / "map.bmp"
    path.write_bytes(b"BM")
    with pytest.raises(ValueError, match=r"map\.bmp: unsupported world file type"):
        load_world(path)


def test_barn_map_loads(barn_dir):
    world = load_world(barn_dir / "world_0.yaml")
    assert world.geometry.shape == (290, 90)
    assert world.bounds == pytest.approx((-4.5, -0.5, 0.0, 14.0))
    with (barn_dir / "tasks.csv").open() as f:
        task = next(r for r in csv.DictReader(f) if r["world"] == "barn-0")
    start = (float(task["start_x"]), float(task["start_y"]))
    goal = (float(task["goal_x"]), float(task["goal_y"]))
    assert world.clearance(*start) > 0 and world.clearance(*goal) > 0
    assert 1500 < world.occupied.sum() < 2500                      # 1881 black pixels


def test_barn_worlds_are_built_in_with_the_benchmarks_start_and_goal(barn_dir):
    barn = [w for w in list_worlds() if w.kind == "barn"]
    assert [w.name for w in barn] == [f"barn-{6 * i}" for i in range(50)]
    assert all(w.start.xy == (-2.25, 3.0) and w.goal == (-2.25, 13.0) for w in barn)
    world = load_world("barn-12")
    assert world.kind == "barn" and world.start.yaw == pytest.approx(math.pi / 2, abs=1e-6)
    as_file = load_world(barn_dir / "world_12.yaml")
    assert np.array_equal(world.occupied, as_file.occupied)
    assert world.geometry == as_file.geometry


def test_unknown_world_suggests_the_nearest_name():
    with pytest.raises(ValueError, match="did you mean 'course-a'"):
        load_world("corse-a")
    with pytest.raises(ValueError, match="did you mean 'barn-78'"):
        load_world("barn-7")
