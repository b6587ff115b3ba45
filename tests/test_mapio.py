"""ROS map and ASCII map I/O: known pixels, nav2 thresholds, round trips, errors."""

import numpy as np
import pytest
from PIL import Image

from sonarnav.geometry import GridGeometry
from sonarnav.world.mapio import (
    occupancy_to_pixels,
    read_ascii_map,
    read_ros_map,
    write_ros_map,
)


def _write_map(folder, image_rows, *, name="map", fmt="pgm", image_mode="L", **keys):
    """Write an image (rows top first) and a YAML referencing it; return the YAML path."""
    image = folder / f"{name}.{fmt}"
    Image.fromarray(np.asarray(image_rows, dtype=np.uint8), mode=image_mode).save(image)
    doc = {"image": image.name, "resolution": 0.5, "origin": "[-1.0, 2.0, 0.0]",
           "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
    doc.update(keys)
    yaml_path = folder / f"{name}.yaml"
    yaml_path.write_text("".join(f"{k}: {v}\n" for k, v in doc.items()))
    return yaml_path


# A 3-row x 4-column image, the one black pixel in the lower-left corner (last image row).
CORNER = [[254, 254, 254, 254],
          [254, 254, 254, 254],
          [0, 254, 254, 254]]


def test_black_pixel_in_lower_left_corner_is_cell_0_0(tmp_path):
    ros_map = read_ros_map(_write_map(tmp_path, CORNER))
    assert ros_map.occupancy.shape == (3, 4)
    assert ros_map.occupancy[0, 0] == 100
    assert ros_map.occupancy.sum() == 100          # every other cell is free (0)
    g = ros_map.geometry
    assert (g.origin_x, g.origin_y, g.resolution) == (-1.0, 2.0, 0.5)
    assert g.cell_to_world(0, 0) == pytest.approx((-0.75, 2.25))   # origin + 0.5 res
    assert g.world_to_cell(-0.75, 2.25) == (0, 0)


def test_negate_swaps_black_and_white(tmp_path):
    occ = read_ros_map(_write_map(tmp_path, CORNER, negate=1)).occupancy
    assert occ[0, 0] == 0                   # black, negated: p = 0 -> free
    assert np.all(occ.ravel()[1:] == 100)   # 254, negated: p = 254/255 -> occupied


def test_trinary_thresholds(tmp_path):
    # p = (255 - v)/255: v=89 -> 0.651 > 0.65; v=90 -> 0.647; v=205 -> 0.19608 >= 0.196;
    # v=206 -> 0.1922 < 0.196.
    occ = read_ros_map(_write_map(tmp_path, [[89, 90, 205, 206]])).occupancy
    assert occ.tolist() == [[100, -1, -1, 0]]


def test_scale_mode_interpolates_between_thresholds(tmp_path):
    # thresholds 0.25 / 0.75. v=51: p=0.8 -> 100; v=102: p=0.6, ratio 0.7 -> 1 + 68.6 = 70;
    # v=191: p=0.25098, ratio 0.00196 -> 1; v=204: p=0.2 -> 0.
    path = _write_map(tmp_path, [[51, 102, 191, 204]], mode="scale", occupied_thresh=0.75,
                      free_thresh=0.25)
    assert read_ros_map(path).occupancy.tolist() == [[100, 70, 1, 0]]


def test_scale_mode_transparent_pixel_is_unknown(tmp_path):
    rgba = np.zeros((1, 2, 4), dtype=np.uint8)
    rgba[..., 3] = [255, 0]                 # black: opaque, then fully transparent
    path = _write_map(tmp_path, rgba, fmt="png", image_mode="RGBA", mode="scale")
    assert read_ros_map(path).occupancy.tolist() == [[100, -1]]


def test_colour_channels_are_averaged(tmp_path):
    # (0, 0, 255): shade 85/255 = 1/3, p = 2/3 > 0.65 -> occupied; (0, 255, 255): p = 1/3.
    rgb = np.array([[[0, 0, 255], [0, 255, 255]]], dtype=np.uint8)
    path = _write_map(tmp_path, rgb, fmt="png", image_mode="RGB")
    assert read_ros_map(path).occupancy.tolist() == [[100, -1]]


def test_raw_mode_keeps_values(tmp_path):
    path = _write_map(tmp_path, [[0, 37, 100, 101, 255]], mode="raw")
    assert read_ros_map(path).occupancy.tolist() == [[0, 37, 100, -1, -1]]


@pytest.mark.parametrize("fmt", ["pgm", "png"])
def test_write_then_read_round_trip_keeps_unknown(tmp_path, fmt):
    occupancy = np.array([[100, 0, -1, 0, 0],
                          [0, -1, -1, 100, 0],
                          [0, 0, 0, 0, 100]], dtype=np.int8)
    geometry = GridGeometry(1.5, -2.0, 0.05, 5, 3)
    path = write_ros_map(tmp_path / "out.yaml", occupancy_to_pixels(occupancy), geometry,
                         image_format=fmt)
    assert (tmp_path / f"out.{fmt}").is_file()
    back = read_ros_map(path)
    np.testing.assert_array_equal(back.occupancy, occupancy)
    assert back.geometry == geometry
    assert back.meta["free_thresh"] == pytest.approx(0.196)


def test_pgm_and_png_give_the_same_grid(tmp_path):
    rng = np.random.default_rng(3)
    pixels = rng.choice(np.array([0, 205, 254], dtype=np.uint8), size=(7, 9))
    geometry = GridGeometry(0.0, 0.0, 0.1, 9, 7)
    a = read_ros_map(write_ros_map(tmp_path / "a.yaml", pixels, geometry))
    b = read_ros_map(write_ros_map(tmp_path / "b.yaml", pixels, geometry, image_format="png"))
    np.testing.assert_array_equal(a.occupancy, b.occupancy)
    assert set(np.unique(a.occupancy)) == {-1, 0, 100}


def test_written_image_has_top_row_first(tmp_path):
    pixels = np.full((2, 3), 254, dtype=np.uint8)
    pixels[0, 0] = 0                          # bottom-left cell
    write_ros_map(tmp_path / "m.yaml", pixels, GridGeometry(0, 0, 1.0, 3, 2))
    image = np.asarray(Image.open(tmp_path / "m.pgm"))
    assert image[1, 0] == 0 and image[0, 0] == 254


def test_occupancy_to_pixels_trinary():
    occ = np.array([-1, 0, 19, 20, 50, 65, 100], dtype=np.int8)
    assert occupancy_to_pixels(occ).tolist() == [205, 254, 254, 254, 205, 0, 0]


def test_ascii_map_first_line_is_top_row():
    occupied, geometry = read_ascii_map("\n#..\n...\n..#\n", 0.25)
    assert occupied.shape == (3, 3)
    assert occupied[2, 0] and occupied[0, 2]
    assert occupied.sum() == 2
    assert geometry == GridGeometry(0.0, 0.0, 0.25, 3, 3)


@pytest.mark.parametrize(("text", "match"), [
    ("##\n#\n", "line 2 has 1 characters"),
    ("#x\n", "line 1 contains 'x'"),
    ("\n\n", "empty"),
])
def test_ascii_map_errors_name_the_source(text, match):
    with pytest.raises(ValueError, match=f"rooms.txt: {match}"):
        read_ascii_map(text, 0.05, source="rooms.txt")


def test_ascii_map_rejects_bad_resolution():
    with pytest.raises(ValueError, match="resolution"):
        read_ascii_map("#.\n", 0.0)


def test_missing_yaml(tmp_path):
    with pytest.raises(ValueError, match=r"nothere\.yaml"):
        read_ros_map(tmp_path / "nothere.yaml")


def test_missing_image(tmp_path):
    path = _write_map(tmp_path, CORNER)
    (tmp_path / "map.pgm").unlink()
    with pytest.raises(ValueError, match=r"map\.yaml: key 'image'.*not found"):
        read_ros_map(path)


def test_corrupt_image(tmp_path):
    path = _write_map(tmp_path, CORNER)
    (tmp_path / "map.pgm").write_bytes(b"P5\n4 3\n255\n\x00")   # truncated pixel data
    with pytest.raises(ValueError, match=r"map\.yaml: key 'image': cannot read"):
        read_ros_map(path)


@pytest.mark.parametrize(("key", "value", "match"), [
    ("resolution", "abc", "'resolution' must be a finite number"),
    ("resolution", "-0.05", r"'resolution' must be in \[0.001, 10\] m per pixel"),
    ("resolution", "0", r"'resolution' must be in \[0.001, 10\]"),
    ("mode", "fuzzy", "'mode' must be one of trinary, scale, raw"),
    ("origin", "[1.0, 2.0, 0.5]", "only yaw 0"),
    ("origin", "[1.0, 2.0]", r"'origin' must be \[x, y, yaw\]"),
    ("negate", "2", "'negate' must be 0 or 1"),
    ("free_thresh", "0.9", "must be below 'occupied_thresh'"),
    ("colour", "red", "unknown key"),
])
def test_bad_yaml_values_name_file_and_key(tmp_path, key, value, match):
    path = _write_map(tmp_path, CORNER, **{key: value})
    with pytest.raises(ValueError, match=rf"map\.yaml: .*{match}"):
        read_ros_map(path)


def test_missing_keys_are_listed(tmp_path):
    path = tmp_path / "bare.yaml"
    path.write_text("image: bare.pgm\nnegate: 0\n")
    with pytest.raises(ValueError, match=r"bare\.yaml: missing key\(s\) resolution, origin"):
        read_ros_map(path)


def test_write_rejects_mismatched_geometry(tmp_path):
    with pytest.raises(ValueError, match="does not match"):
        write_ros_map(tmp_path / "m.yaml", np.zeros((2, 2), np.uint8),
                      GridGeometry(0, 0, 1.0, 3, 2))


def test_write_rejects_bad_mode_and_leaves_no_files(tmp_path):
    with pytest.raises(ValueError, match="'mode' must be one of"):
        write_ros_map(tmp_path / "m.yaml", np.zeros((2, 3), np.uint8),
                      GridGeometry(0, 0, 1.0, 3, 2), mode="fuzzy")
    assert list(tmp_path.iterdir()) == []
