"""The certainty grid of chapter 3: voting and de-voting on a Cartesian grid.

(Over 400 lines: the grid keeps the NumPy reference of its compiled vote beside it, and
its export and quality score.)

Every cell holds an integer certainty ``c`` in ``[0, c_max]`` (default 20); a cell is
occupied when ``c >= threshold`` (10). All cells start at ``initial`` (9), just below the
threshold, so unexplored space is "probably free, quick to confirm" (§3.2).

One sonar reading at range ``r`` (§3.1–3.2), on a grid of cell side ``h``:

1. *vote*: every cell whose centre lies inside the beam on the range arc,
   ``|rho − r| <= h/2``, gains ``vote_up``;
2. *de-vote*: every beam cell in front of the arc, ``rho < r − h/2``, loses ``vote_down``
   (an obstacle cannot be seen behind another);
3. no return (``nan``): with ``devote_on_miss`` every beam cell out to the maximum range
   loses ``vote_down``;
4. counts are clamped to ``[0, c_max]`` (the maximum keeps a hovering vehicle from piling
   up votes on the arc, §3.2).

That is ``grid.model = "voting"``, the default. ``grid.model = "carving"``
(``mapping.carving``) keeps the counts and changes only which arc cells a return votes:
those that other returns have not seen free.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from PIL import Image
from scipy import ndimage
from scipy.spatial import cKDTree

from sonarnav import detmath
from sonarnav.config import GridConfig, SonarConfig
from sonarnav.geometry import GridGeometry
from sonarnav.mapping.carving import carve_reading, carve_reference
from sonarnav.mapping.kernels import TILE, devote_miss_unhidden, stamp_tiles, vote_reading
from sonarnav.sensing.sonar import Beam
from sonarnav.world.mapio import read_ros_map, write_ros_map

# Pixel values of ``CertaintyGrid.to_image`` (thesis figure 3.2).
OCCUPIED_PIXEL = 0
UNEXPLORED_PIXEL = 128
FREE_PIXEL = 255
_LINEAGES = itertools.count()   # CertaintyGrid.lineage: (process, number), never reused


class CertaintyGrid:
    """Certainty counts ``counts[iy, ix]`` (int16) over a ``GridGeometry``, and which cells
    any beam has covered so far (``explored[iy, ix]``, bool: voted, de-voted, or looked
    through by a beam that returned nothing) and which have ever been on a return's arc
    (``echoed``). With ``config.model == "carving"``, ``free_seen[iy, ix]`` and
    ``arc_seen[iy, ix]`` (uint8) count the returns whose beams swept each cell free and
    the returns that voted it (``mapping.carving``; empty arrays for the thesis's voting).

    Change tracking: ``update_count`` readings have been applied, and
    ``tile_stamps[ty, tx]`` (int64) is the number of the last one whose beam reached a cell
    of the tile of ``mapping.kernels.TILE`` × ``TILE`` cells at ``(tx, ty)`` (0: none).
    ``lineage`` names the grid, copies included (``copy.deepcopy`` keeps it; two grids
    made apart never share it, unlike ``id``, which a later grid may reuse): a layer that
    derives state from the map (``mapping.tracking``) rereads only the tiles stamped since
    it last looked. Code that writes ``counts``, ``explored`` or ``echoed`` directly calls
    ``touch`` afterwards.

    Parameters
    ----------
    geometry : GridGeometry
        Placement and cell size of the grid (``config.cell_m`` is not consulted here).
    config : GridConfig, optional
        Vote increments, clamp, threshold and initial value (default ``GridConfig()``).
    beam : Beam, optional
        Beam of the sonars whose readings are voted (default: that of ``SonarConfig()``).
    """

    def __init__(self, geometry: GridGeometry, config: GridConfig | None = None,
                 beam: Beam | None = None) -> None:
        self.geometry = geometry
        self.config = config or GridConfig()
        self.beam = beam or Beam.from_config(SonarConfig())
        self.counts = np.full(geometry.shape, self.config.initial, dtype=np.int16)
        self.explored = np.zeros(geometry.shape, dtype=bool)
        self.echoed = np.zeros(geometry.shape, dtype=bool)
        seen_shape = geometry.shape if self.config.model == "carving" else (0, 0)
        self.free_seen = np.zeros(seen_shape, dtype=np.uint8)
        self.arc_seen = np.zeros(seen_shape, dtype=np.uint8)
        h, w = geometry.shape
        self.tile_stamps = np.zeros((-(-h // TILE), -(-w // TILE)), dtype=np.int64)
        self.update_count = 0
        self.lineage = (os.getpid(), next(_LINEAGES))

    def touch(self) -> None:
        """Record that any cell may have changed (stamp every tile): for code that writes
        ``counts``, ``explored`` or ``echoed`` itself instead of through ``update``."""
        self.update_count += 1
        self.tile_stamps[...] = self.update_count

    @classmethod
    def for_world(cls, world, config, grid: GridConfig | None = None) -> CertaintyGrid:
        """A grid of ``grid.cell_m`` cells covering ``world.bounds`` plus the margin.

        ``world`` needs only ``bounds`` = ``(x_min, y_min, x_max, y_max)`` (m); ``config`` is
        a :class:`~sonarnav.config.Config` (its sonar group gives the beam); ``grid`` the
        grid's parameters, ``config.grid`` by default. The margin (``grid.margin_m``)
        leaves room for the boundary walls the sonars see (§3.1: overestimating the
        environment is preferred).
        """
        grid = grid or config.grid
        x_min, y_min, x_max, y_max = world.bounds
        m = grid.margin_m
        geometry = GridGeometry.covering(x_min - m, y_min - m, x_max + m, y_max + m,
                                         grid.cell_m)
        return cls(geometry, grid, Beam.from_config(config.sonar))

    @property
    def threshold(self) -> int:
        """Votes at which a cell counts as occupied."""
        return self.config.threshold

    @property
    def occupied(self) -> np.ndarray:
        """Boolean array ``[iy, ix]``: cells at or above the occupancy threshold."""
        return self.counts >= self.config.threshold

    def window(self, x: float, y: float, size: int) -> np.ndarray:
        """Active window: the ``size × size`` counts centred on the cell containing (x, y).

        ``window[j, i]`` follows the grid convention (row 0 at the bottom); the vehicle's
        cell is ``window[size // 2, size // 2]``. Cells beyond the grid read 0 (free):
        the grid is laid out larger than the world, whose bounds the sonars see.
        """
        return self._window_of(self.counts, x, y, size, 0)

    def undeclared_window(self, x: float, y: float, size: int) -> np.ndarray:
        """Which cells of the same window as ``window`` are not yet declared free (bool):
        no beam has covered them, or they were on a return's arc and de-votes have not
        yet brought them below max(initial, 1). Cells beyond the grid are free, as
        ``window`` reads them 0. Whether ``devote_on_miss`` is on or ``initial`` is 0
        changes what a beam does to the counts, not which cells it declares."""
        explored = self._window_of(self.explored, x, y, size, True)
        echoed = self._window_of(self.echoed, x, y, size, False)
        counts = self._window_of(self.counts, x, y, size, 0)
        return ~explored | (echoed & (counts >= max(self.config.initial, 1)))

    def _window_of(self, array: np.ndarray, x: float, y: float, size: int,
                   outside) -> np.ndarray:
        if size < 1 or size % 2 == 0:
            raise ValueError(f"active window size must be a positive odd number of cells, "
                             f"got {size!r}")
        ix, iy = self.geometry.world_to_cell(x, y)
        half = size // 2
        out = np.full((size, size), outside, dtype=array.dtype)
        h, w = self.geometry.shape
        y0, y1 = iy - half, iy + half + 1
        x0, x1 = ix - half, ix + half + 1
        sy0, sy1 = max(y0, 0), min(y1, h)
        sx0, sx1 = max(x0, 0), min(x1, w)
        if sy0 < sy1 and sx0 < sx1:
            out[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = array[sy0:sy1, sx0:sx1]
        return out

    def _beam_block(self, x: float, y: float, heading: float, max_range: float):
        """The beam's bounding box of cells and which of them lie in the beam.

        Returns ``(rows, cols, mask, rho)``: slices into ``counts``, and arrays of the
        box's shape with the containment mask and the centre distances (m); ``None``
        when the box misses the grid.
        """
        g = self.geometry
        c, s = detmath.cos(heading), detmath.sin(heading)
        w = self.beam.max_half_width_m
        x_lo = x + min(0.0, max_range * c) - w * abs(s)
        x_hi = x + max(0.0, max_range * c) + w * abs(s)
        y_lo = y + min(0.0, max_range * s) - w * abs(c)
        y_hi = y + max(0.0, max_range * s) + w * abs(c)
        ix0 = max(math.ceil((x_lo - g.origin_x) / g.resolution - 0.5), 0)
        ix1 = min(math.floor((x_hi - g.origin_x) / g.resolution - 0.5), g.width - 1)
        iy0 = max(math.ceil((y_lo - g.origin_y) / g.resolution - 0.5), 0)
        iy1 = min(math.floor((y_hi - g.origin_y) / g.resolution - 0.5), g.height - 1)
        if ix0 > ix1 or iy0 > iy1:
            return None
        dx = g.origin_x + (np.arange(ix0, ix1 + 1) + 0.5) * g.resolution - x
        dy = g.origin_y + (np.arange(iy0, iy1 + 1) + 0.5) * g.resolution - y
        mask, rho = self.beam.contains(dx[np.newaxis, :], dy[:, np.newaxis], heading,
                                       max_range)
        return slice(iy0, iy1 + 1), slice(ix0, ix1 + 1), mask, rho

    def beam_cells(self, x: float, y: float, heading: float, max_range: float):
        """Cells of the grid whose centres lie inside a beam.

        Parameters
        ----------
        x, y : float
            Sensor position (m), ``map`` frame.
        heading : float
            Beam axis (rad).
        max_range : float
            Range limit (m) of the beam (cell centres with ``rho <= max_range``).

        Returns
        -------
        iy, ix : int ndarray, shape (n,)
            Row and column indices (``counts[iy, ix]``), each cell once.
        rho : float ndarray, shape (n,)
            Distance (m) of each cell centre from the sensor.
        """
        block = self._beam_block(x, y, heading, max_range)
        if block is None:
            return np.empty(0, dtype=int), np.empty(0, dtype=int), np.empty(0)
        rows, cols, mask, rho = block
        jy, jx = np.nonzero(mask)
        return jy + rows.start, jx + cols.start, rho[jy, jx]

    def update(self, reading) -> None:
        """Vote and de-vote the cells of one sonar reading (§3.1–3.2, module docstring), and
        mark the cells its beam covered (out to the return, or to maximum range) explored.

        ``reading`` needs ``x``, ``y``, ``heading`` (sensor position, m, and beam axis,
        rad) and ``range_m`` (m, ``nan`` = no return), as :class:`sonarnav.types.Reading`.
        The compiled kernel ``mapping.kernels.vote_reading`` (``mapping.carving.carve_reading``
        with ``config.model == "carving"``), cell for cell the same as
        :meth:`update_reference`.
        """
        r = float(reading.range_m)
        cfg = self.config
        if math.isnan(r):
            limit = self.beam.max_range_m
            vote_down = cfg.vote_down if cfg.devote_on_miss else 0
        elif math.isfinite(r) and r >= 0:
            limit = r + 0.5 * self.geometry.resolution
            vote_down = cfg.vote_down
        else:
            raise ValueError(f"reading.range_m must be a range >= 0 m or nan (no "
                             f"return), got {reading.range_m!r}")
        heading = reading.heading
        self.update_count = seq = self.update_count + 1
        if math.isnan(r) and cfg.miss_shadow and vote_down:
            devote_miss_unhidden(self.counts, self.explored, self.echoed, self._grid_params,
                                 reading.x, reading.y, detmath.cos(heading), detmath.sin(heading),
                                 self.beam._shape.tan_a, self.beam.max_half_width_m, limit,
                                 vote_down, cfg.threshold, self.tile_stamps, seq)
            return
        if cfg.model == "carving":
            carve_reading(self.counts, self.explored, self.echoed, self.free_seen,
                          self.arc_seen, self._grid_params, reading.x, reading.y,
                          detmath.cos(heading), detmath.sin(heading), self.beam._shape.tan_a,
                          self.beam.max_half_width_m, limit, r, cfg.vote_up, vote_down,
                          cfg.c_max, cfg.carve_free, cfg.carve_ratio, self.tile_stamps, seq)
            return
        vote_reading(self.counts, self.explored, self.echoed, self._grid_params,
                     reading.x, reading.y, detmath.cos(heading), detmath.sin(heading),
                     self.beam._shape.tan_a, self.beam.max_half_width_m, limit, r,
                     cfg.vote_up, vote_down, cfg.c_max, self.tile_stamps, seq)

    @cached_property
    def _grid_params(self) -> np.ndarray:
        """``(origin_x, origin_y, resolution, width, height)`` for the kernel."""
        g = self.geometry
        return np.array([g.origin_x, g.origin_y, g.resolution, g.width, g.height],
                        dtype=float)

    def update_reference(self, reading) -> None:
        """:meth:`update` in NumPy, formula by formula: the oracle of the compiled kernel.

        ``reading`` needs ``x``, ``y``, ``heading`` (sensor position, m, and beam axis,
        rad) and ``range_m`` (m, ``nan`` = no return), as :class:`sonarnav.types.Reading`.
        """
        r = float(reading.range_m)
        half = 0.5 * self.geometry.resolution
        cfg = self.config
        self.update_count += 1
        # a missed echo changes nothing but counts, so carving and voting agree on it
        if cfg.model == "carving" and not (math.isnan(r) and cfg.miss_shadow):
            self._carve_reference(reading, r, half)
            return
        if math.isnan(r):
            block = self._beam_block(reading.x, reading.y, reading.heading,
                                     self.beam.max_range_m)
            if block is None:
                return
            rows, cols, mask, _ = block
            self._stamp(rows, cols)
            self.explored[rows, cols] |= mask
            if not cfg.devote_on_miss or cfg.vote_down == 0:
                return
            if cfg.miss_shadow:
                mask = mask & self.echoed[rows, cols] & ~self._hidden_reference(reading,
                                                                                rows, cols)
            delta = mask * np.int16(-cfg.vote_down)
        else:
            if not (math.isfinite(r) and r >= 0):
                raise ValueError(f"reading.range_m must be a range >= 0 m or nan (no "
                                 f"return), got {reading.range_m!r}")
            block = self._beam_block(reading.x, reading.y, reading.heading, r + half)
            if block is None:
                return
            rows, cols, mask, rho = block
            self._stamp(rows, cols)
            self.explored[rows, cols] |= mask
            arc = mask & (rho >= r - half)
            self.echoed[rows, cols] |= arc
            delta = np.where(arc, np.int16(cfg.vote_up), np.int16(-cfg.vote_down)) * mask
        sub = self.counts[rows, cols]  # a view: the update is in place
        sub += delta
        np.maximum(sub, 0, out=sub)
        np.minimum(sub, cfg.c_max, out=sub)

    def _stamp(self, rows: slice, cols: slice) -> None:
        """``mapping.kernels.stamp_tiles`` for the reference: the tiles of a beam block."""
        stamp_tiles(self.tile_stamps, cols.start, cols.stop - 1, rows.start, rows.stop - 1,
                    self.update_count)

    def _hidden_reference(self, reading, rows: slice, cols: slice) -> np.ndarray:
        """For each cell of the block: is an occupied cell other than itself on the line of
        sight from the sensor to its centre (sampled every half cell, the sensor's end
        included, the centre excluded; ``mapping.kernels.hidden``)? Counts before the
        reading."""
        g = self.geometry
        res, threshold = g.resolution, self.config.threshold
        out = np.zeros((rows.stop - rows.start, cols.stop - cols.start), dtype=bool)
        for iy in range(rows.start, rows.stop):
            for ix in range(cols.start, cols.stop):
                dx = g.origin_x + (ix + 0.5) * res - reading.x
                dy = g.origin_y + (iy + 0.5) * res - reading.y
                n = max(1, math.ceil(detmath.hypot(dx, dy) / (0.5 * res)))
                for k in range(n):
                    jx = math.floor((reading.x + k / n * dx - g.origin_x) / res)
                    jy = math.floor((reading.y + k / n * dy - g.origin_y) / res)
                    if (jx, jy) != (ix, iy) and g.contains_cell(jx, jy) \
                            and self.counts[jy, jx] >= threshold:
                        out[iy - rows.start, ix - cols.start] = True
                        break
        return out

    def _carve_reference(self, reading, r: float, half: float) -> None:
        """:meth:`update_reference` for ``model == "carving"`` (``carving.carve_reference``)."""
        cfg = self.config
        if math.isnan(r):
            limit = self.beam.max_range_m
            vote_down = cfg.vote_down if cfg.devote_on_miss else 0
        elif math.isfinite(r) and r >= 0:
            limit, vote_down = r + half, cfg.vote_down
        else:
            raise ValueError(f"reading.range_m must be a range >= 0 m or nan (no "
                             f"return), got {reading.range_m!r}")
        block = self._beam_block(reading.x, reading.y, reading.heading, limit)
        if block is None:
            return
        self._stamp(block[0], block[1])
        carve_reference(self.counts, self.explored, self.echoed, self.free_seen,
                        self.arc_seen, block, r, half, cfg.vote_up, vote_down, cfg.c_max,
                        cfg.carve_free, cfg.carve_ratio)

    def to_image(self) -> np.ndarray:
        """The certainty map as a grey image ``uint8 [iy, ix]`` (row 0 at the bottom).

        0 (black): occupied, ``c >= threshold``; 255 (white): declared free,
        ``c < initial``; 128 (grey): unexplored or undecided (the rest) — thesis fig. 3.2.
        """
        image = np.full(self.counts.shape, UNEXPLORED_PIXEL, dtype=np.uint8)
        image[self.counts < self.config.initial] = FREE_PIXEL
        image[self.counts >= self.config.threshold] = OCCUPIED_PIXEL
        return image

    def save_png(self, path: str | Path) -> Path:
        """Write :meth:`to_image` as an 8-bit grey PNG, north up (top row = largest y)."""
        path = Path(path)
        Image.fromarray(np.ascontiguousarray(self.to_image()[::-1])).save(path)
        return path

    @staticmethod
    def counts_path(yaml_path: str | Path) -> Path:
        """Where :meth:`save_ros_map` puts the exact counts: ``<stem>.counts.npy``."""
        return Path(yaml_path).with_suffix(".counts.npy")

    def save_ros_map(self, yaml_path: str | Path) -> Path:
        """Write a ROS ``map_server`` map in ``raw`` mode plus the exact counts.

        Pixel = ``round(100·c / c_max)`` (raw mode: the occupancy value in percent). The
        counts themselves, ``int16 [iy, ix]`` with row 0 at the bottom, go to
        :meth:`counts_path` (``numpy.save``), so :meth:`load_ros_map` restores them exactly.
        Returns the YAML path.
        """
        pixels = np.rint(self.counts * (100.0 / self.config.c_max)).astype(np.uint8)
        path = write_ros_map(yaml_path, pixels, self.geometry, mode="raw")
        np.save(self.counts_path(yaml_path), self.counts)
        return Path(path)

    @classmethod
    def load_ros_map(cls, yaml_path: str | Path, config: GridConfig | None = None,
                     beam: Beam | None = None) -> CertaintyGrid:
        """Read a map written by :meth:`save_ros_map` (or any ROS map).

        The counts come from :meth:`counts_path` when that file exists; otherwise they
        are ``round(occupancy·c_max / 100)``, unknown (−1) cells reading ``initial``.
        """
        ros = read_ros_map(yaml_path)
        grid = cls(ros.geometry, config, beam)
        counts_file = cls.counts_path(yaml_path)
        if counts_file.exists():
            counts = np.load(counts_file)
            if counts.shape != grid.counts.shape:
                raise ValueError(f"{counts_file}: counts of shape {counts.shape} do not "
                                 f"match the map {yaml_path} of shape {grid.counts.shape}")
        else:
            occupancy = np.asarray(ros.occupancy, dtype=float)
            counts = np.where(occupancy < 0, grid.config.initial,
                              np.rint(occupancy * grid.config.c_max / 100.0))
        grid.counts[...] = np.clip(counts, 0, grid.config.c_max)
        grid.explored[...] = grid.counts != grid.config.initial   # what the file can tell
        grid.echoed[...] = grid.counts > grid.config.initial
        return grid


@dataclass(frozen=True)
class MapQuality:
    """How well a certainty grid matches the truth (see :func:`map_quality`).

    ``precision`` and ``recall`` are fractions in [0, 1] (nan when their denominator,
    ``n_marked`` or ``n_boundary``, is 0).
    """

    precision: float
    recall: float
    n_marked: int
    n_boundary: int


def map_quality(grid: CertaintyGrid, truth_points, sensor_xy, *,
                near_m: float = 3.0) -> MapQuality:
    """Precision and recall of the occupied cells of ``grid`` against the truth.

    Parameters
    ----------
    grid : CertaintyGrid
    truth_points : ndarray, shape (N, 2)
        Obstacle boundary points (m), e.g. ``World.obstacle_points``.
    sensor_xy : ndarray, shape (M, 2)
        Positions (m) the sonars were read from (e.g. the flown path).
    near_m : float
        Only boundary cells whose centre came within this distance (m) of a sensor
        position count towards recall.

    Returns
    -------
    MapQuality
        ``precision``: fraction of occupied cells (``c >= threshold``) with a truth point
        in the same cell or one of its 8 neighbours. ``recall``: fraction of truth
        boundary cells (grid cells holding a truth point) within ``near_m`` of a sensor
        position that have an occupied cell within one cell (8-neighbourhood).
    """
    if not (math.isfinite(near_m) and near_m >= 0):
        raise ValueError(f"map_quality: near_m must be a distance >= 0 m, got {near_m!r}")
    truth_points = _points(truth_points, "truth_points")
    sensor_xy = _points(sensor_xy, "sensor_xy")
    g = grid.geometry
    ix, iy = g.world_to_cell(truth_points[:, 0], truth_points[:, 1])
    # A one-cell ring around the grid so that truth just outside counts for edge cells.
    truth = np.zeros((g.height + 2, g.width + 2), dtype=bool)
    keep = (ix >= -1) & (ix <= g.width) & (iy >= -1) & (iy <= g.height)
    truth[iy[keep] + 1, ix[keep] + 1] = True
    square = np.ones((3, 3), dtype=bool)
    truth_near = ndimage.binary_dilation(truth, square)[1:-1, 1:-1]
    boundary = truth[1:-1, 1:-1]
    marked = grid.occupied
    n_marked = int(marked.sum())
    precision = (marked & truth_near).sum() / n_marked if n_marked else math.nan

    by, bx = np.nonzero(boundary)
    if len(sensor_xy) and len(by):
        cx, cy = g.cell_to_world(bx, by)
        # no distance_upper_bound: the tree's bound is strict, and near_m is inclusive
        dist, _ = cKDTree(sensor_xy).query(np.column_stack([cx, cy]))
        near = np.asarray(dist) <= near_m
    else:
        near = np.zeros(len(by), dtype=bool)
    marked_near = ndimage.binary_dilation(marked, square)
    n_boundary = int(near.sum())
    hits = marked_near[by[near], bx[near]].sum()
    recall = hits / n_boundary if n_boundary else math.nan
    return MapQuality(float(precision), float(recall), n_marked, n_boundary)


def _points(points, name: str) -> np.ndarray:
    array = np.asarray(points, dtype=float)
    if array.size == 0:
        return np.empty((0, 2))
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"map_quality: {name} must be an (N, 2) array of points in "
                         f"metres, got shape {array.shape}")
    return array
