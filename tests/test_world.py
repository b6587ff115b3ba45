"""Ground-truth World: clearance, swept-disc collisions, obstacle points, shape worlds."""

import math

import numpy as np
import pytest

from sonarnav.geometry import GridGeometry, Pose
from sonarnav.world import World, WorldError
from sonarnav.world.shapes import Shape, rasterise, read_shape_world

RES = 0.05


def wall_world() -> World:
    """5 m x 3 m at 0.05 m with a one-cell wall across it at x ∈ [2.50, 2.55]."""
    geometry = GridGeometry(0.0, 0.0, RES, 100, 60)
    occupied = np.zeros(geometry.shape, dtype=bool)
    occupied[:, 50] = True
    return World(occupied, geometry, name="wall")


def test_clearance_at_known_distances_from_the_wall_and_borders():
    world = wall_world()
    assert world.clearance(2.0, 1.5) == pytest.approx(0.5)      # wall face at x = 2.5
    assert world.clearance(2.01, 1.5) == pytest.approx(0.49)
    assert world.clearance(2.85, 1.5) == pytest.approx(0.3)     # far face at x = 2.55
    assert world.clearance(0.3, 1.5) == pytest.approx(0.3)      # west border is solid
    assert world.clearance(1.0, 2.9) == pytest.approx(0.1)      # north border
    assert world.clearance(2.52, 1.5) == 0.0                    # inside the wall
    assert world.clearance(-0.1, 1.5) == 0.0                    # outside the map
    assert world.clearance(5.0, 1.5) == 0.0                     # on the east edge: outside


def test_clearance_to_a_corner_is_euclidean():
    geometry = GridGeometry(0.0, 0.0, RES, 60, 60)
    occupied = np.zeros(geometry.shape, dtype=bool)
    occupied[30, 30] = True                                     # square [1.5, 1.55]^2
    world = World(occupied, geometry)
    assert world.clearance(1.2, 1.1) == pytest.approx(math.hypot(0.3, 0.4))
    assert world.clearance(1.7, 1.525) == pytest.approx(0.15)


def test_clearance_matches_brute_force_and_broadcasts():
    rng = np.random.default_rng(7)
    geometry = GridGeometry(-1.0, 0.5, RES, 80, 50)
    occupied = rng.random(geometry.shape) < 0.01
    world = World(occupied, geometry)
    pts = rng.uniform([-1.0, 0.5], [3.0, 3.0], size=(500, 2))
    got = world.clearance(pts[:, 0], pts[:, 1])
    # brute force: distance to every occupied square, and to the outside of the map
    iy, ix = np.nonzero(occupied)
    cx, cy = geometry.cell_to_world(ix, iy)
    dx = np.maximum(np.abs(pts[:, :1] - cx) - RES / 2, 0)
    dy = np.maximum(np.abs(pts[:, 1:] - cy) - RES / 2, 0)
    border = np.minimum.reduce([pts[:, 0] + 1.0, 3.0 - pts[:, 0], pts[:, 1] - 0.5,
                                3.0 - pts[:, 1]])
    expected = np.minimum(np.hypot(dx, dy).min(axis=1), border)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9)
    assert world.clearance(pts[:3, :1], pts[:2, 1]).shape == (3, 2)


def test_clearance_field_is_clearance_at_cell_centres():
    world = wall_world()
    field = world.clearance_field
    assert field.shape == (60, 100)
    x, y = world.geometry.cell_to_world(39, 30)                 # centre (1.975, 1.525)
    assert field[30, 39] == pytest.approx(world.clearance(x, y), abs=1e-6)
    assert field[30, 39] == pytest.approx(2.5 - 1.975, abs=1e-6)
    assert np.all(field[:, 50] == 0.0)
    assert not field.flags.writeable


def test_collides_catches_a_fast_disc_jumping_a_one_cell_wall():
    world = wall_world()
    # one 0.1524 m step (1.524 m/s for 0.1 s): both endpoints 0.05 m clear of the wall,
    # the middle of the step is inside it
    assert world.clearance(2.45, 1.5) > 0.02 and world.clearance(2.6024, 1.5) > 0.02
    assert world.collides((2.45, 1.5), (2.6024, 1.5), 0.02)
    assert world.collides(Pose(2.45, 1.5), Pose(2.6, 1.5), 0.0)   # a point is caught too
    assert not world.collides((2.0, 1.0), (2.15, 1.0), 0.27)     # end 0.35 m from the wall
    assert world.collides((2.1, 1.0), (2.25, 1.0), 0.27)         # end 0.25 m from the wall
    assert not world.collides((2.2, 1.0), (2.2, 1.0), 0.27)      # at rest, 0.3 m clear
    assert world.collides((2.2, 1.0), (2.2, 1.0), 0.31)


def test_collides_does_not_flag_a_clear_path():
    world = wall_world()
    assert not world.collides((1.0, 1.5), (2.0, 1.5), 0.27)      # clearance >= 0.5
    assert not world.collides((1.0, 0.5), (2.0, 2.5), 0.27)      # borders 0.5 m away
    assert world.collides((1.0, 0.5), (2.0, 2.5), 0.55)


def test_collides_rejects_a_negative_radius():
    with pytest.raises(ValueError, match="radius"):
        wall_world().collides((1, 1), (2, 1), -0.1)


def test_obstacle_points_are_boundary_cells_and_the_outside_ring():
    geometry = GridGeometry(0.0, 0.0, 1.0, 5, 5)
    occupied = np.zeros(geometry.shape, dtype=bool)
    occupied[1:4, 1:4] = True                                    # 3 x 3 block
    world = World(occupied, geometry)
    points = world.obstacle_points
    # ring around the 5 x 5 map: 7*4 - 4 = 24 cells; block: 8 of 9 cells (not the centre)
    assert points.shape == (32, 2)
    as_set = {tuple(p) for p in points}
    assert (-0.5, -0.5) in as_set and (5.5, 2.5) in as_set       # ring, corner included
    assert (1.5, 1.5) in as_set and (2.5, 2.5) not in as_set     # block edge, not centre
    assert np.hypot(*(points - [0.5, 0.5]).T).min() == pytest.approx(1.0)


def test_surface_is_the_solid_cells_with_a_free_edge_neighbour():
    geometry = GridGeometry(0.0, 0.0, 1.0, 5, 5)
    occupied = np.zeros(geometry.shape, dtype=bool)
    occupied[1:4, 1:4] = True                                    # 3 x 3 block
    surface = World(occupied, geometry).surface
    # ring: 5 cells along each side of the map (not its corners); block: 8 of 9 cells
    assert len(surface) == 28 and surface.half == 0.5
    as_set = {tuple(p) for p in surface.centres}
    assert (-0.5, 2.5) in as_set and (-0.5, -0.5) not in as_set  # ring side, not corner
    assert (1.5, 1.5) in as_set and (2.5, 2.5) not in as_set
    assert surface.tree.n == 28


def test_solid_at_uses_the_cell_of_the_point_and_a_tolerance():
    surface = wall_world().surface                               # wall x ∈ [2.50, 2.55]
    assert surface.solid_at(2.52, 1.5) and surface.solid_at(2.50, 1.5)
    assert not surface.solid_at(2.49, 1.5) and not surface.solid_at(2.56, 1.5)
    assert surface.solid_at(2.5 - 1e-10, 1.5, tolerance=1e-9)
    assert surface.solid_at(2.55 + 1e-10, 1.5, tolerance=1e-9)
    assert not surface.solid_at(2.5 - 1e-8, 1.5, tolerance=1e-9)
    assert surface.solid_at(-0.01, 1.0) and surface.solid_at(5.0, 1.0)  # outside the map
    assert surface.solid_at(1e-10, 1.0, tolerance=1e-9)                 # on the border
    assert not surface.solid_at(0.01, 1.0, tolerance=1e-9)


def test_world_validates_its_inputs():
    geometry = GridGeometry(0.0, 0.0, 1.0, 3, 2)
    with pytest.raises(WorldError, match="shape"):
        World(np.zeros((3, 3), bool), geometry)
    with pytest.raises(WorldError, match="kind must be one of"):
        World(np.zeros((2, 3), bool), geometry, kind="maze")
    blocked = np.zeros((2, 3), bool)
    blocked[0, 0] = True
    with pytest.raises(WorldError, match=r"start .* inside an obstacle"):
        World(blocked, geometry, start=Pose(0.5, 0.5))
    with pytest.raises(WorldError, match=r"goal .* outside the bounds"):
        World(blocked, geometry, goal=(3.5, 0.5))
    world = World(blocked, geometry, start=Pose(2.5, 1.5, 1.0), goal=(1.5, 0.5))
    assert world.bounds == (0.0, 0.0, 3.0, 2.0) and world.size_m == (3.0, 2.0)
    assert not world.occupied.flags.writeable


# ------------------------------------------------------------------ rasterising shapes

GRID = GridGeometry(0.0, 0.0, RES, 120, 120)


def cells(shape: Shape) -> np.ndarray:
    return rasterise([shape], GRID)


def test_rect_covers_exactly_its_cells():
    grid = cells(Shape("rect", {"min": [1.0, 1.0], "max": [2.0, 3.0]}))
    assert grid.sum() == 20 * 40
    assert grid[20, 20] and grid[59, 39] and not grid[60, 39] and not grid[19, 20]


def test_circle_area_within_a_cell_size_tolerance():
    grid = cells(Shape("circle", {"center": [3.0, 3.0], "radius": 1.0}))
    area = grid.sum() * RES**2
    assert abs(area - math.pi) < 2 * math.pi * 1.0 * RES / 2     # perimeter x half a cell
    assert grid[60, 60] and not grid[60, 81]


def test_wall_thickness_and_length():
    grid = cells(Shape("wall", {"from": [1.0, 2.0], "to": [4.0, 2.0], "thickness": 0.2}))
    assert grid[:, 45].sum() == 4                                 # 0.2 m thick
    assert grid[39, :].sum() == 60                                # 3.0 m long, flat ends
    diagonal = cells(Shape("wall", {"from": [1.0, 1.0], "to": [4.0, 4.0], "thickness": 0.4}))
    assert diagonal.sum() * RES**2 == pytest.approx(3 * math.sqrt(2) * 0.4, rel=0.03)


def test_polygon_area_and_carving():
    triangle = cells(Shape("polygon", {"points": [[1, 1], [3, 1], [1, 3]]}))
    assert triangle.sum() * RES**2 == pytest.approx(2.0, abs=2 * (2 + 2 + 2.83) * RES / 2)
    square = cells(Shape("polygon", {"points": [[1, 1], [2, 1], [2, 3], [1, 3]]}))
    np.testing.assert_array_equal(square, cells(Shape("rect", {"min": [1, 1], "max": [2, 3]})))
    carved = rasterise([Shape("rect", {"min": [1, 1], "max": [2, 3]}),
                        Shape("rect", {"min": [1, 2], "max": [2, 3]}, solid=False)], GRID)
    assert carved.sum() == 20 * 20


# ------------------------------------------------------------------ shape-world files

WORLD_YAML = """\
kind: scenario
description: test world
bounds: [0, 0, 4, 3]
resolution_m: 0.05
start: [0.5, 0.5, 90]
goal: [3.5, 2.5]
shapes:
  - {type: wall, from: [2, 0], to: [2, 2], thickness: 0.1}
  - {type: circle, center: [3, 1], radius: 0.25}
"""


def test_shape_world_file_loads(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(WORLD_YAML)
    world = read_shape_world(path)
    assert world.name == "tiny" and world.kind == "scenario"
    assert world.geometry.shape == (60, 80)
    assert world.start == Pose(0.5, 0.5, math.pi / 2)
    assert world.goal == (3.5, 2.5)
    assert world.clearance(1.5, 1.0) == pytest.approx(0.45)      # wall face at x = 1.95
    assert world.occupied[20, 60]                                 # circle centre (3, 1)


@pytest.mark.parametrize(("change", "match"), [
    (("kind: scenario", "kind: scenario\ncolour: red"), "unknown key 'colour'"),
    (("thickness: 0.1", "thikness: 0.1"), r"shapes\[0\] \(wall\): unknown key 'thikness'.*"
                                          "did you mean 'thickness'"),
    (("type: circle", "type: blob"), r"shapes\[1\]: 'type' must be one of"),
    (("radius: 0.25", "radius: -1"), "'radius' must be a positive number"),
    (("bounds: [0, 0, 4, 3]", "bounds: [0, 0, 4]"), "'bounds' must be a list of 4"),
    (("bounds: [0, 0, 4, 3]\n", ""), "missing key 'bounds'"),
    (("resolution_m: 0.05", "resolution_m: 0"), "'resolution_m' must be a positive"),
    (("kind: scenario", "kind: maze"), "'kind' must be one of"),
    (("goal: [3.5, 2.5]", "goal: [5, 2.5]"), "'goal' .* outside 'bounds'"),
    (("start: [0.5, 0.5, 90]", "start: [3, 1, 0]"), "start .* inside an obstacle"),
])
def test_shape_world_errors_name_the_file_and_key(tmp_path, change, match):
    path = tmp_path / "broken.yaml"
    path.write_text(WORLD_YAML.replace(*change))
    with pytest.raises(WorldError, match=rf"broken\.yaml: .*{match}"):
        read_shape_world(path)


def test_missing_shape_world_file(tmp_path):
    with pytest.raises(ValueError, match=r"absent\.yaml: world file not found"):
        read_shape_world(tmp_path / "absent.yaml")
