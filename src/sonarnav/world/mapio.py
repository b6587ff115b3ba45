"""ROS ``map_server`` / nav2 occupancy maps (YAML + PGM/PNG) and ASCII maps.

A ROS map is a YAML file beside an image::

    image: room.pgm          # relative to the YAML file
    resolution: 0.05         # metres per pixel
    origin: [-1.0, -2.0, 0]  # lower-left corner of the lower-left pixel: x, y (m), yaw (rad)
    negate: 0
    occupied_thresh: 0.65
    free_thresh: 0.196
    mode: trinary            # trinary | scale | raw (optional, default trinary)

Reading follows nav2 ``map_io``: the colour channels of a pixel are averaged to a shade
``s`` in [0, 1] (in trinary mode the alpha channel is averaged in too) and the occupancy
probability is ``p = 1 − s`` (``p = s`` with ``negate: 1``).

* trinary: ``p > occupied_thresh`` → 100, ``p < free_thresh`` → 0, otherwise −1 (unknown);
* scale: as trinary at the ends; in between ``1 + 98 · (p − free) / (occ − free)``
  rounded (1 … 99); any transparency → −1;
* raw: the 8-bit value itself when it lies in 0 … 100 (``negate`` is not applied, as in
  nav2), otherwise −1.

The first image row is the *top* of the map; arrays here are ``grid[iy, ix]`` with row 0
at the bottom (``geometry`` module), so rows are flipped on reading and writing. A
non-zero ``origin`` yaw is rejected: rotated maps are not supported.

The writer's default ``free_thresh`` is 0.196 so that the unknown shade 205
(``p = 50/255 ≈ 0.196``) is read back as unknown rather than free.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from PIL import Image, UnidentifiedImageError

from sonarnav.geometry import MAX_GRID_CELLS, GridGeometry
from sonarnav.safeload import InputError, load_yaml, read_text
from sonarnav.world.truth import WorldError

MODES = ("trinary", "scale", "raw")
IMAGE_FORMATS = ("pgm", "png")
OCCUPIED, FREE, UNKNOWN = 100, 0, -1
# Pixel values a trinary map is written with (the map_saver convention).
OCCUPIED_PIXEL, FREE_PIXEL, UNKNOWN_PIXEL = 0, 254, 205

_REQUIRED_KEYS = ("image", "resolution", "origin")
_OPTIONAL_KEYS = {"negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196,
                  "mode": "trinary"}
_ASCII_OBSTACLE, _ASCII_FREE = "#", "."
MIN_RESOLUTION_M, MAX_RESOLUTION_M = 1e-3, 10.0   # accepted metres per pixel
# keys only a ROS map YAML has (a shape world has 'resolution_m', not 'resolution')
ROS_MAP_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh",
                "mode")


@dataclass(frozen=True)
class RosMap:
    """An occupancy map as ``nav_msgs/OccupancyGrid`` holds it.

    Attributes
    ----------
    occupancy : ndarray of int8, shape (height, width)
        ``occupancy[iy, ix]``, row 0 at the bottom: −1 unknown, 0 free … 100 occupied.
    geometry : GridGeometry
        Origin (lower-left corner, m) and resolution (m) of the grid.
    meta : dict
        The YAML keys as read (with defaults filled in) plus ``yaml_path``.
    """

    occupancy: np.ndarray
    geometry: GridGeometry
    meta: dict[str, Any] = field(default_factory=dict)

    def obstacles(self, *, unknown_is_obstacle: bool = True) -> np.ndarray:
        """Bool ``[iy, ix]``: cells with occupancy ≥ 50 (and unknown cells, by default).

        Unknown space counts as solid by default, like everything outside the map.
        """
        solid = self.occupancy >= 50
        if unknown_is_obstacle:
            solid |= self.occupancy < 0
        return solid


def _fail(path: Path | str, message: str) -> WorldError:
    return WorldError(f"{path}: {message}")


def _number(where: Path | str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(where, f"key '{key}' must be a finite number, got {value!r}")
    return float(value)


def read_map_yaml(yaml_path: str | Path) -> dict[str, Any]:
    """Read and validate the YAML of a ROS map; return its keys with defaults filled in.

    Raises
    ------
    WorldError
        Missing file, invalid YAML, or any problem ``check_map_meta`` finds; the message
        names the file and the key.
    """
    path = Path(yaml_path)
    if not path.is_file():
        raise _fail(path, "map YAML file not found")
    try:
        doc = load_yaml(read_text(path, "map YAML"), str(path))
    except InputError as exc:
        raise WorldError(str(exc)) from None
    return check_map_meta(doc, path)


def check_map_meta(doc: Any, where: Path | str) -> dict[str, Any]:
    """Validate the keys of a ROS map YAML document; return them with defaults filled in.

    Raises
    ------
    WorldError
        Missing or unknown keys, a non-positive resolution, a malformed or rotated
        origin, thresholds outside [0, 1] or not ``free < occupied``, ``negate`` not 0/1,
        or an unknown mode. Messages start with ``where`` and name the key.
    """
    if not isinstance(doc, dict):
        raise _fail(where, "a ROS map YAML must be a mapping with keys "
                           f"{', '.join(_REQUIRED_KEYS + tuple(_OPTIONAL_KEYS))}")
    missing = [k for k in _REQUIRED_KEYS if k not in doc]
    if missing:
        raise _fail(where, f"missing key(s) {', '.join(missing)} "
                           f"(required: {', '.join(_REQUIRED_KEYS)})")
    unknown = sorted(map(str, set(doc) - set(_REQUIRED_KEYS) - set(_OPTIONAL_KEYS)))
    if unknown:
        raise _fail(where, f"unknown key(s) {', '.join(unknown)} (accepted: "
                           f"{', '.join(_REQUIRED_KEYS + tuple(_OPTIONAL_KEYS))})")
    meta = {**_OPTIONAL_KEYS, **doc}

    if not isinstance(meta["image"], str) or not meta["image"]:
        raise _fail(where, f"key 'image' must be a file name, got {meta['image']!r}")
    meta["resolution"] = _number(where, "resolution", meta["resolution"])
    if not MIN_RESOLUTION_M <= meta["resolution"] <= MAX_RESOLUTION_M:
        raise _fail(where, f"key 'resolution' must be in [{MIN_RESOLUTION_M:g}, "
                           f"{MAX_RESOLUTION_M:g}] m per pixel, got {meta['resolution']!r}")
    origin = meta["origin"]
    if not isinstance(origin, list | tuple) or len(origin) != 3:
        raise _fail(where, f"key 'origin' must be [x, y, yaw], got {origin!r}")
    origin = [_number(where, "origin", v) for v in origin]
    if abs(origin[2]) > 1e-9:
        raise _fail(where, f"key 'origin' has yaw {origin[2]!r} rad; only yaw 0 is supported")
    meta["origin"] = origin
    for key in ("occupied_thresh", "free_thresh"):
        meta[key] = _number(where, key, meta[key])
        if not 0.0 <= meta[key] <= 1.0:
            raise _fail(where, f"key '{key}' must be in [0, 1], got {meta[key]!r}")
    if meta["free_thresh"] >= meta["occupied_thresh"]:
        raise _fail(where, f"key 'free_thresh' ({meta['free_thresh']}) must be below "
                           f"'occupied_thresh' ({meta['occupied_thresh']})")
    if meta["negate"] not in (0, 1):  # also accepts True / False
        raise _fail(where, f"key 'negate' must be 0 or 1, got {meta['negate']!r}")
    meta["negate"] = int(meta["negate"])
    if meta["mode"] not in MODES:
        raise _fail(where, f"key 'mode' must be one of {', '.join(MODES)}, "
                           f"got {meta['mode']!r}")
    return meta


def _read_pixels(image_path: Path, yaml_path: Path, mode: str):
    """Image as (shade float [0, 1], opaque bool), both ``[row, col]`` top row first."""
    if not image_path.is_file():
        raise _fail(yaml_path, f"key 'image': image file {image_path} not found")
    try:
        # Image.open reads only the header: the size is checked before any decoding
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            opened_image = Image.open(image_path)
        with opened_image as opened:
            width, height = opened.size
            if width * height > MAX_GRID_CELLS:
                raise _fail(yaml_path, f"key 'image': {image_path} is {width} x {height} "
                                       f"pixels; at most {MAX_GRID_CELLS:,} are accepted")
            opened.load()
            im: Image.Image = opened
            if im.mode == "P":
                im = im.convert("RGBA" if "transparency" in im.info else "RGB")
            elif im.mode == "1":
                im = im.convert("L")
            if im.mode not in ("L", "LA", "RGB", "RGBA"):
                raise _fail(yaml_path, f"key 'image': unsupported image mode {im.mode} in "
                                       f"{image_path} (accepted: 8-bit grey or colour)")
            data = np.asarray(im, dtype=float)
            has_alpha = im.mode in ("LA", "RGBA")
    except (OSError, UnidentifiedImageError, SyntaxError, ValueError, EOFError,
            Image.DecompressionBombError, Image.DecompressionBombWarning) as exc:
        if isinstance(exc, WorldError):
            raise
        why = (f"larger than {MAX_GRID_CELLS:,} pixels"
               if isinstance(exc, Image.DecompressionBombError | Image.DecompressionBombWarning)
               else " ".join(str(exc).split()))
        raise _fail(yaml_path, f"key 'image': cannot read image {image_path} ({why})") from None
    if data.ndim == 2:
        data = data[:, :, None]
    colour = data[:, :, :-1] if has_alpha else data
    opaque = data[:, :, -1] >= 255 if has_alpha else np.ones(data.shape[:2], bool)
    channels = data if (has_alpha and mode == "trinary") else colour
    return channels.mean(axis=2) / 255.0, opaque


def pixels_to_occupancy(shade: np.ndarray, meta: dict[str, Any],
                        opaque: np.ndarray | None = None) -> np.ndarray:
    """nav2 conversion of pixel shades (float in [0, 1]) to occupancy (int8, −1 … 100).

    ``meta`` holds ``mode``, ``negate``, ``occupied_thresh`` and ``free_thresh``;
    ``opaque`` (bool, same shape) marks fully opaque pixels (scale mode only).
    """
    shade = np.asarray(shade, dtype=float)
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if meta["mode"] == "raw":
        value = np.rint(shade * 255.0)
        keep = (value >= FREE) & (value <= OCCUPIED)
        out[keep] = value[keep].astype(np.int8)
        return out
    p = shade if meta["negate"] else 1.0 - shade
    occ_t, free_t = meta["occupied_thresh"], meta["free_thresh"]
    if meta["mode"] == "scale":
        ratio = (p - free_t) / (occ_t - free_t)
        between = (p >= free_t) & (p <= occ_t)
        out[between] = np.rint(1.0 + 98.0 * ratio[between]).astype(np.int8)
    out[p > occ_t] = OCCUPIED
    out[p < free_t] = FREE
    if meta["mode"] == "scale" and opaque is not None:
        out[~opaque] = UNKNOWN
    return out


def read_ros_map(yaml_path: str | Path) -> RosMap:
    """Read a ROS ``map_server`` / nav2 map (YAML + PGM or PNG).

    Parameters
    ----------
    yaml_path : str or Path
        The map's YAML file; its ``image`` is resolved relative to the YAML's folder.

    Returns
    -------
    RosMap
        ``occupancy[iy, ix]`` (int8, row 0 = bottom image row) and its ``GridGeometry``.

    Raises
    ------
    WorldError
        For any problem with the YAML (see ``read_map_yaml``) or the image (missing,
        corrupt, unsupported mode); the message names the file and key.
    """
    path = Path(yaml_path)
    meta = read_map_yaml(path)
    image_path = Path(meta["image"])
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    shade, opaque = _read_pixels(image_path, path, meta["mode"])
    occupancy = pixels_to_occupancy(shade[::-1], meta, opaque[::-1])
    height, width = occupancy.shape
    try:
        geometry = GridGeometry(meta["origin"][0], meta["origin"][1], meta["resolution"],
                                width, height)
    except ValueError as exc:
        raise _fail(path, f"key 'origin' or 'resolution': {exc}") from None
    meta["yaml_path"] = str(path)
    return RosMap(np.ascontiguousarray(occupancy), geometry, meta)


def occupancy_to_pixels(occupancy: np.ndarray, *, occupied_thresh: float = 0.65,
                        free_thresh: float = 0.196) -> np.ndarray:
    """Trinary pixels (uint8 ``[iy, ix]``) for an occupancy grid, as nav2 ``map_saver``.

    ``occupancy ≥ round(100·occupied_thresh)`` → 0 (black), ``0 ≤ occupancy ≤
    round(100·free_thresh)`` → 254 (white), anything else (unknown, in between) → 205.
    """
    occ = np.asarray(occupancy)
    pixels = np.full(occ.shape, UNKNOWN_PIXEL, dtype=np.uint8)
    pixels[(occ >= 0) & (occ <= round(100 * free_thresh))] = FREE_PIXEL
    pixels[(occ >= round(100 * occupied_thresh)) & (occ <= OCCUPIED)] = OCCUPIED_PIXEL
    return pixels


def write_ros_map(yaml_path: str | Path, pixels: np.ndarray, geometry: GridGeometry, *,
                  mode: str = "trinary", negate: int = 0, occupied_thresh: float = 0.65,
                  free_thresh: float = 0.196, image_format: str = "pgm") -> Path:
    """Write ``pixels`` as a ROS map: ``<stem>.pgm`` or ``<stem>.png`` beside the YAML.

    Parameters
    ----------
    yaml_path : str or Path
        YAML file to write; the image gets the same stem and the ``image_format`` suffix
        and is referenced by its bare file name.
    pixels : ndarray of uint8, shape (height, width)
        Grey values ``[iy, ix]`` with row 0 at the bottom (flipped on writing). For a
        trinary map, ``occupancy_to_pixels`` makes them from an occupancy grid.
    geometry : GridGeometry
        Origin and resolution written to the YAML; its shape must match ``pixels``.
    mode, negate, occupied_thresh, free_thresh
        Written to the YAML for the reader (validated first, as ``check_map_meta``).
    image_format : {"pgm", "png"}

    Returns
    -------
    Path
        The YAML path.
    """
    path = Path(yaml_path)
    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8 or pixels.ndim != 2:
        raise ValueError(f"write_ros_map: pixels must be a 2-D uint8 array, "
                         f"got {pixels.dtype} with shape {pixels.shape}")
    if pixels.shape != geometry.shape:
        raise ValueError(f"write_ros_map: pixels shape {pixels.shape} does not match "
                         f"geometry shape {geometry.shape}")
    if image_format not in IMAGE_FORMATS:
        raise ValueError(f"write_ros_map: image_format must be one of "
                         f"{', '.join(IMAGE_FORMATS)}, got {image_format!r}")
    image_name = f"{path.stem}.{image_format}"
    doc = {
        "image": image_name,
        "mode": mode,
        "resolution": float(geometry.resolution),
        "origin": [float(geometry.origin_x), float(geometry.origin_y), 0.0],
        "negate": int(negate),
        "occupied_thresh": float(occupied_thresh),
        "free_thresh": float(free_thresh),
    }
    check_map_meta(doc, "write_ros_map")
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.ascontiguousarray(pixels[::-1])).save(
        path.with_name(image_name), format="PPM" if image_format == "pgm" else "PNG")
    path.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    return path


def read_ascii_map(text: str, resolution: float, *,
                   source: str = "<string>") -> tuple[np.ndarray, GridGeometry]:
    """Parse an ASCII map: ``#`` obstacle, ``.`` free; the first line is the top row.

    Blank lines before and after the map are ignored; every map line must have the same
    length. The grid's origin is (0, 0).

    Returns
    -------
    occupied : ndarray of bool, shape (rows, columns), ``[iy, ix]`` row 0 at the bottom
    geometry : GridGeometry
    """
    if not (isinstance(resolution, int | float) and math.isfinite(resolution)
            and resolution > 0):
        raise WorldError(f"{source}: resolution must be a positive number of metres, "
                             f"got {resolution!r}")
    lines = [line.rstrip() for line in text.splitlines()]
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    if not lines:
        raise WorldError(f"{source}: empty ASCII map")
    width = len(lines[0])
    if width * len(lines) > MAX_GRID_CELLS:
        raise WorldError(f"{source}: {width} x {len(lines)} characters; at most "
                         f"{MAX_GRID_CELLS:,} cells are accepted")
    for number, line in enumerate(lines, start=1):
        if len(line) != width:
            raise WorldError(f"{source}: line {number} has {len(line)} characters, "
                                 f"expected {width} like line 1")
        bad = set(line) - {_ASCII_OBSTACLE, _ASCII_FREE}
        if bad:
            raise WorldError(f"{source}: line {number} contains {''.join(sorted(bad))!r}; "
                                 f"accepted: '{_ASCII_OBSTACLE}' obstacle, "
                                 f"'{_ASCII_FREE}' free")
    chars = np.array([list(line) for line in lines])
    occupied = np.ascontiguousarray((chars == _ASCII_OBSTACLE)[::-1])
    return occupied, GridGeometry(0.0, 0.0, float(resolution), width, len(lines))
