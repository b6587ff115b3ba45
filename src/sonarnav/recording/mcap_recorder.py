"""MCAP recordings of a flight, for Foxglove (``McapRecorder``) and for reading back
(``read_recording``).

``McapRecorder`` is a ``Recorder``: give it to ``run_episode(…, recorders=[…])`` or a
``Simulator`` and it writes the episode as it flies; give it to the MAVLink companion
(``sonarnav companion --record``) with no world and it writes a real flight the same way,
less the truth topics, which nobody on board knows. Log times are the flight's time
(t = 0 at take-off, shown by Foxglove as 1970-01-01 00:00:00): simulated, or the
vehicle's own clock. Messages are
JSON with the schemas of ``recording.foxglove_schemas``. Frames follow REP 103/105: ``map``
(x east, y north, z up) is the fixed frame, ``odom`` the frame of the motion sensors
(the odometry integrated alone: continuous, drifting) and ``base_link`` the vehicle
(x forward, y left) where it believes it is, at its altitude: ``map`` → ``odom`` is the
localisation's correction, ``odom`` → ``base_link`` the odometry (``types.Belief``). The
vehicle's map, its readings and its decisions live in that frame, as on board; the true
pose is on ``/truth/pose`` (with ``localization.method = truth`` the two coincide). Each
sonar has its frame, child of ``base_link``:
``sonar_forward`` (along x), ``sonar_pan`` (turned by the pan angle, x along the beam
axis) and ``sonar_down`` (x pointing down).

Poses and grids are written with the first state of each ``pose_period_s`` and
``grid_period_s`` of flight time (in the simulator: every so many physics ticks).

Topics (counts for an episode of N physics ticks, R_s readings of sonar s, D decisions;
the ``/truth`` topics only with a world):

==========================  =========================  ======================================
topic                       schema                     when
==========================  =========================  ======================================
``/tf``                     foxglove.FrameTransform    map→odom and odom→base_link every
                                                       pose sample;
                                                       base_link→sonar_* at every reading
                                                       of that sonar; sonar_down once
``/map/truth``              foxglove.Grid              once at t = 0 (field ``occupancy``:
                                                       0 free, 100 occupied, int8)
``/map/certainty``          foxglove.Grid              every ``grid_period_s`` and at the
                                                       end (``certainty``: votes, uint8;
                                                       ``occupancy``: 100 occupied, 0
                                                       declared free (below the initial
                                                       value), −1 unexplored, int8)
``/vehicle/pose``           foxglove.PoseInFrame       every ``pose_period_s`` and at the
                                                       end: the believed pose
``/vehicle/path``           foxglove.PosesInFrame      with each certainty grid: the believed
                                                       poses so far
``/truth/pose``             foxglove.PoseInFrame       with ``/vehicle/pose``: the true pose
``/truth/path``             foxglove.PosesInFrame      with ``/vehicle/path``: the true poses
``/goal``                   foxglove.PoseInFrame       once at t = 0
``/sonar/<s>/range``        foxglove.LaserScan         every reading: rays across the beam at
                                                       the range (none for no return)
``/sonar/<s>/beam``         foxglove.SceneUpdate       every reading: the beam's outline out
                                                       to the range (max range, faint, when
                                                       nothing came back)
``/planner/command``        sonarnav.Command           every decision
``/planner/histogram``      sonarnav.PolarHistogram    every decision of a VFH-family planner
``/planner/scene``          foxglove.SceneUpdate       every decision: chosen direction,
                                                       commanded velocity, polar histogram
                                                       (and the route of vfh-star-global)
``/route/path``             foxglove.PosesInFrame      every decision of vfh-star-global:
                                                       the global route on its own map
``/route/subgoal``          foxglove.PoseInFrame       every such decision: the sub-goal
                                                       handed to VFH*
                                                       around the vehicle
``/episode``                foxglove.Log               once at the end: the outcome
==========================  =========================  ======================================

The MCAP metadata record ``sonarnav`` holds the world, planner, outcome and the
parameters (JSON). Writing needs the optional extra ``sonarnav[record]`` (the ``mcap``
package).
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import GridGeometry, angle_diff, sector_angle
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.recording import foxglove_schemas as fx
from sonarnav.recording.base import DecisionRecord
from sonarnav.sensing.sonar import Beam
from sonarnav.types import Belief, Reading, VehicleState

BEAM_RGBA = {"forward": fx.color(0.12, 0.47, 0.71, 0.9), "pan": fx.color(1.0, 0.5, 0.05, 0.9)}
SCAN_RAYS = 9                 # rays of a LaserScan across the beam at the range
ROSE_RADIUS_M = (0.6, 2.0)    # polar histogram drawn between these radii round the vehicle


class RecordingError(ValueError):
    """A recording that cannot be written or read: missing extra, bad rate, bad file."""


def require_mcap(what: str):
    """The ``mcap`` package; ``RecordingError`` naming ``what`` needs it if absent."""
    try:  # optional extra: imported only where a recording is written or read
        import mcap.reader
        import mcap.writer
    except ImportError:
        raise RecordingError(f"{what} needs the optional MCAP extra: pip install "
                             "'sonarnav[record]'") from None
    return mcap


def _every(period_s: float, dt_s: float, name: str) -> int:
    if not (math.isfinite(period_s) and period_s > 0):
        raise RecordingError(f"{name} must be a positive number of seconds, got {period_s!r}")
    return max(1, round(period_s / dt_s))


class McapRecorder:
    """Writes one episode to an MCAP file at ``path`` (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The ``.mcap`` file to write (parents created, an existing file replaced).
    world : World or None
        Ground truth (its occupancy becomes ``/map/truth``, the true states
        ``/truth/pose`` and ``/truth/path``); None on board, where nobody knows it.
    goal : (float, float)
        The goal (m, ``map`` frame).
    config : Config
        The episode's parameters (physics step, sonar beam, altitude, vehicle radius).
    grid_period_s : float
        Time between certainty grids (s of flight; rounded to whole physics ticks).
    pose_period_s : float
        Time between vehicle poses and map→base_link transforms (s of flight; rounded
        to whole physics ticks).
    metadata : dict, optional
        Extra ``str → str`` entries for the ``sonarnav`` metadata record (e.g. planner).
    """

    def __init__(self, path: str | Path, world, goal: tuple[float, float], config: Config,
                 *, grid_period_s: float = 0.5, pose_period_s: float = 0.05,
                 metadata: dict[str, str] | None = None) -> None:
        mcap = require_mcap("recording a flight")
        dt = config.sim.physics_dt_s
        self.periods = {"grid": _every(grid_period_s, dt, "grid_period_s") * dt,
                        "pose": _every(pose_period_s, dt, "pose_period_s") * dt}
        self.world, self.goal, self.config = world, goal, config
        self.beam = Beam.from_config(config.sonar)
        self.metadata = {**({"world": world.name} if world is not None else {}),
                         **(metadata or {}),
                         "config": json.dumps(config.to_dict(), sort_keys=True)}
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = self.path.open("wb")
        self._writer = mcap.writer.Writer(self._stream)
        self._writer.start(profile="", library="sonarnav")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._path_poses: list[dict[str, Any]] = []     # believed
        self._truth_poses: list[dict[str, Any]] = []
        self._last: tuple[float, VehicleState | None, Belief, CertaintyGrid] | None = None
        self._sampled = {"grid": -1, "pose": -1}    # index of the last period written
        self._written = {"grid": -1.0, "pose": -1.0}   # time (s) of the last one written
        self.counts: dict[str, int] = {}      # messages written per topic

    # ------------------------------------------------------------------ writing

    def _write(self, topic: str, schema: str, t_s: float, message: dict[str, Any]) -> None:
        if schema not in self._schemas:
            self._schemas[schema] = self._writer.register_schema(
                name=schema, encoding="jsonschema",
                data=json.dumps(fx.SCHEMAS[schema]).encode())
        if topic not in self._channels:
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=self._schemas[schema])
        ns = fx.nanoseconds(t_s)
        self._writer.add_message(self._channels[topic], log_time=ns, publish_time=ns,
                                 data=json.dumps(message, separators=(",", ":")).encode())
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def _grid(self, t_s: float, geometry: GridGeometry,
              fields: list[tuple[str, int, np.ndarray]]) -> dict[str, Any]:
        """``foxglove.Grid`` of byte-sized ``fields`` (name, numeric type, array [iy, ix])
        packed cell by cell, row 0 at the bottom (``pose`` = the lower-left corner)."""
        packed = np.stack([a.astype(np.uint8 if kind == fx.UINT8 else np.int8)
                           .view(np.uint8) for _, kind, a in fields], axis=-1)
        return {"timestamp": fx.stamp(t_s), "frame_id": "map",
                "pose": fx.pose(geometry.origin_x, geometry.origin_y, 0.0),
                "column_count": geometry.width,
                "cell_size": {"x": geometry.resolution, "y": geometry.resolution},
                "row_stride": geometry.width * len(fields), "cell_stride": len(fields),
                "fields": [{"name": name, "offset": i, "type": kind}
                           for i, (name, kind, _) in enumerate(fields)],
                "data": base64.b64encode(packed.tobytes()).decode("ascii")}

    def _start(self, t_s: float) -> None:
        altitude = self.config.vehicle.altitude_m
        if self.world is not None:
            self._write("/map/truth", "foxglove.Grid", t_s, self._grid(
                t_s, self.world.geometry,
                [("occupancy", fx.INT8, np.where(self.world.occupied, 100, 0))]))
        self._write("/goal", "foxglove.PoseInFrame", t_s, {
            "timestamp": fx.stamp(t_s), "frame_id": "map",
            "pose": fx.pose(self.goal[0], self.goal[1], 0.0, altitude)})
        down = fx.frame_transform(t_s, "base_link", "sonar_down", 0.0, 0.0, 0.0, 0.0)
        down["rotation"] = {"x": 0.0, "y": math.sqrt(0.5), "z": 0.0, "w": math.sqrt(0.5)}
        self._write("/tf", "foxglove.FrameTransform", t_s, down)

    def _pose(self, t_s: float, state: VehicleState | None, belief: Belief) -> None:
        """REP 105: map → odom (the localisation's correction), odom → base_link (the
        odometry) at the believed altitude; the believed and (with a world) the true
        pose in map."""
        correction, odom, altitude = belief.map_to_odom(), belief.odom, belief.state.altitude
        self._write("/tf", "foxglove.FrameTransform", t_s, fx.frame_transform(
            t_s, "map", "odom", correction.x, correction.y, 0.0, correction.yaw))
        self._write("/tf", "foxglove.FrameTransform", t_s, fx.frame_transform(
            t_s, "odom", "base_link", odom.x, odom.y, altitude, odom.yaw))
        for topic, s, path in (("/vehicle", belief.state, self._path_poses),
                               ("/truth", state, self._truth_poses)):
            if s is None or (topic == "/truth" and self.world is None):
                continue
            pose = fx.pose(s.x, s.y, s.yaw, s.altitude)
            self._write(f"{topic}/pose", "foxglove.PoseInFrame", t_s,
                        {"timestamp": fx.stamp(t_s), "frame_id": "map", "pose": pose})
            path.append(pose)

    def _certainty(self, t_s: float, grid: CertaintyGrid) -> None:
        # the three shades of the flight figure (fig. 3.2): occupied, below the initial
        # value (declared free), still at or above it (unexplored)
        c = grid.counts
        occupancy = np.where(grid.occupied, 100, np.where(c < grid.config.initial, 0, -1))
        self._write("/map/certainty", "foxglove.Grid", t_s, self._grid(
            t_s, grid.geometry,
            [("certainty", fx.UINT8, c), ("occupancy", fx.INT8, occupancy)]))
        for topic, poses in (("/vehicle/path", self._path_poses),
                             ("/truth/path", self._truth_poses)):
            if topic == "/truth/path" and self.world is None:
                continue
            self._write(topic, "foxglove.PosesInFrame", t_s, {
                "timestamp": fx.stamp(t_s), "frame_id": "map", "poses": poses})

    def _due(self, what: str, t_s: float) -> bool:
        """True for the first state of each period of ``what`` (module docstring)."""
        index = math.floor(t_s / self.periods[what] + 1e-9)
        if index <= self._sampled[what]:
            return False
        self._sampled[what] = index
        self._written[what] = t_s
        return True

    def on_tick(self, tick: int, t_s: float, state: VehicleState | None, belief: Belief,
                grid: CertaintyGrid) -> None:
        """The state at time ``t_s`` (s): the true ``state`` (None on board), the
        ``belief`` and the vehicle's map; ``tick`` is not used (poses and grids are
        sampled by time)."""
        if self._last is None:
            self._start(t_s)
        self._last = (t_s, state, belief, grid)
        if self._due("pose", t_s):
            self._pose(t_s, state, belief)
        if self._due("grid", t_s):
            self._certainty(t_s, grid)

    def on_reading(self, reading: Reading) -> None:
        if self._last is None:
            raise RuntimeError("McapRecorder.on_reading before the first on_tick")
        believed = self._last[2].state   # the readings of a tick follow its on_tick, placed
        t, frame = reading.t_s, f"sonar_{reading.sonar}"     # on the believed pose
        self._write("/tf", "foxglove.FrameTransform", t, fx.frame_transform(
            t, "base_link", frame, 0.0, 0.0, 0.0, angle_diff(reading.heading, believed.yaw)))
        returned = math.isfinite(reading.range_m)
        reach = reading.range_m if returned else self.beam.max_range_m
        half = detmath.atan2(self.beam.half_width(reach), reach)
        self._write(f"/sonar/{reading.sonar}/range", "foxglove.LaserScan", t, {
            "timestamp": fx.stamp(t), "frame_id": frame, "pose": fx.pose(0.0, 0.0, 0.0),
            "start_angle": -half, "end_angle": half,
            "ranges": [reading.range_m] * SCAN_RAYS if returned else [], "intensities": []})
        rgba = dict(BEAM_RGBA.get(reading.sonar, fx.color(0.5, 0.5, 0.5, 0.9)))
        if not returned:
            rgba["a"] = 0.25
        outline = self.beam.outline(reach)
        self._write(f"/sonar/{reading.sonar}/beam", "foxglove.SceneUpdate", t, {
            "deletions": [], "entities": [fx.entity(
                t, frame, "beam", frame_locked=True,
                lines=[fx.line(outline, rgba, kind=fx.LINE_LOOP)])]})

    def on_decision(self, record: DecisionRecord) -> None:
        t, decision, p = record.t_s, record.decision, record.pose
        command = decision.command
        self._write("/planner/command", "sonarnav.Command", t, {
            "timestamp": fx.stamp(t), "heading": command.heading, "speed": command.speed,
            "velocity": {"x": command.speed * detmath.cos(command.heading),
                         "y": command.speed * detmath.sin(command.heading)},
            "direction": decision.direction, "trapped": decision.trapped,
            "searched": decision.searched, "recovery": decision.recovery,
            "compute_s": record.compute_s})
        arrows = [fx.arrow(p.x, p.y, command.heading, max(command.speed, 0.05),
                           fx.color(0.1, 0.1, 0.1, 0.9))]
        if decision.direction is not None:
            arrows.append(fx.arrow(p.x, p.y, decision.direction, 1.0,
                                   fx.color(0.0, 0.6, 0.0, 0.9)))
        lines = []
        histograms = getattr(decision.record, "histograms", None)
        if histograms is not None:
            self._histogram(t, decision.record, histograms)
            lines.append(self._rose(p.x, p.y, histograms))
        route = getattr(decision.record, "route", None)
        if route is not None:
            lines.append(self._route(t, route, decision.record.subgoal))
        self._write("/planner/scene", "foxglove.SceneUpdate", t, {
            "deletions": [], "entities": [fx.entity(t, "map", "decision", arrows=arrows,
                                                    lines=lines)]})

    def _route(self, t_s: float, route, subgoal) -> dict[str, Any]:
        """The global layer of ``vfh-star-global``: its path (``/route/path``) and sub-goal
        (``/route/subgoal``), and the path as a line for the decision's scene."""
        altitude = self.config.vehicle.altitude_m
        self._write("/route/path", "foxglove.PosesInFrame", t_s, {
            "timestamp": fx.stamp(t_s), "frame_id": "map",
            "poses": [fx.pose(float(x), float(y), 0.0, altitude) for x, y in route.path]})
        if subgoal is not None:
            self._write("/route/subgoal", "foxglove.PoseInFrame", t_s, {
                "timestamp": fx.stamp(t_s), "frame_id": "map",
                "pose": fx.pose(subgoal[0], subgoal[1], 0.0, altitude)})
        return fx.line(np.asarray(route.path), fx.color(0.55, 0.2, 0.75), thickness=0.04)

    def _histogram(self, t_s: float, record, histograms) -> None:
        n = len(histograms.primary)
        self._write("/planner/histogram", "sonarnav.PolarHistogram", t_s, {
            "timestamp": fx.stamp(t_s),
            "sector_angle": [float(a) for a in sector_angle(np.arange(n), n)],
            "primary": [float(v) for v in histograms.primary],
            "binary": [bool(v) for v in histograms.binary],
            "masked": [bool(v) for v in histograms.masked],
            "thresholds": [float(v) for v in histograms.thresholds],
            "target_sector": float(histograms.target_sector),
            "chosen_sector": (None if record.chosen_sector is None
                              else float(record.chosen_sector))})

    @staticmethod
    def _rose(x: float, y: float, histograms) -> dict[str, Any]:
        """The primary polar histogram as a closed line round (x, y): sector k at radius
        r0 + (r1 − r0)·h_k / max h, green where the masked histogram is free, red where
        blocked."""
        primary = np.asarray(histograms.primary, dtype=float)
        n = len(primary)
        r0, r1 = ROSE_RADIUS_M
        scale = max(float(primary.max()), *map(float, histograms.thresholds), 1e-9)
        radius = r0 + (r1 - r0) * np.minimum(primary / scale, 1.0)
        angle = sector_angle(np.arange(n), n)
        points = np.stack([x + radius * detmath.cos_array(angle),
                           y + radius * detmath.sin_array(angle)], 1)
        colours = [fx.color(0.85, 0.1, 0.1) if blocked else fx.color(0.1, 0.7, 0.1)
                   for blocked in histograms.masked]
        return fx.line(points, fx.color(0.5, 0.5, 0.5), kind=fx.LINE_LOOP, thickness=0.02,
                       colors=colours)

    def close(self, outcome: str) -> None:
        """Write the final pose, grid and path (unless just written), the outcome as a
        ``foxglove.Log`` and the metadata, and finish the file."""
        if self._last is not None:
            t_s, state, belief, grid = self._last
            if self._written["pose"] != t_s:
                self._pose(t_s, state, belief)
            if self._written["grid"] != t_s:
                self._certainty(t_s, grid)
            level = fx.LOG_INFO if outcome == "reached" else fx.LOG_WARNING
            self._write("/episode", "foxglove.Log", t_s, {
                "timestamp": fx.stamp(t_s), "level": level, "name": "sonarnav",
                "message": f"{outcome} after {t_s:.2f} s", "file": "", "line": 0})
        self._writer.add_metadata("sonarnav", {**self.metadata, "outcome": outcome})
        self._writer.finish()
        self._stream.close()


# ---------------------------------------------------------------------- reading back

@dataclass(frozen=True)
class RecordedMessage:
    """One message of a recording: ``topic``, ``schema`` name, log time ``t_s`` (s) and
    the decoded JSON ``message``."""

    topic: str
    schema: str
    t_s: float
    message: dict[str, Any]


def read_recording(path: str | Path, topics: list[str] | None = None
                   ) -> Iterator[RecordedMessage]:
    """The messages of an MCAP recording in file order (``topics``: only these)."""
    mcap = require_mcap("reading a recording")
    path = Path(path)
    try:
        with path.open("rb") as stream:
            reader = mcap.reader.make_reader(stream)
            for schema, channel, message in reader.iter_messages(topics=topics,
                                                                  log_time_order=False):
                yield RecordedMessage(channel.topic, schema.name if schema else "",
                                      message.log_time / 1e9, json.loads(message.data))
    except mcap.exceptions.McapError as exc:
        raise RecordingError(f"{path} is not a readable MCAP file: {exc}") from None


def recording_metadata(path: str | Path) -> dict[str, str]:
    """The ``sonarnav`` metadata record of a recording (world, outcome, config, …)."""
    mcap = require_mcap("reading a recording")
    with Path(path).open("rb") as stream:
        for record in mcap.reader.make_reader(stream).iter_metadata():
            if record.name == "sonarnav":
                return dict(record.metadata)
    raise RecordingError(f"{path} has no sonarnav metadata record")


def grid_from_message(message: dict[str, Any], field: str) -> tuple[np.ndarray, GridGeometry]:
    """Field ``field`` of a ``foxglove.Grid`` message as an array ``[iy, ix]`` (row 0 at
    the bottom) and its ``GridGeometry`` (the grid's pose must be unrotated)."""
    fields = {f["name"]: f for f in message["fields"]}
    if field not in fields:
        raise RecordingError(f"grid has no field {field!r} (it has: {', '.join(fields)})")
    width = message["column_count"]
    raw = np.frombuffer(base64.b64decode(message["data"]), dtype=np.uint8)
    cells = raw.reshape(-1, message["row_stride"])[:, :width * message["cell_stride"]]
    cells = cells.reshape(-1, width, message["cell_stride"])
    spec = fields[field]
    values = cells[:, :, spec["offset"]]
    if spec["type"] == fx.INT8:
        values = values.view(np.int8)
    position = message["pose"]["position"]
    geometry = GridGeometry(position["x"], position["y"], message["cell_size"]["x"],
                            width, values.shape[0])
    return values.copy(), geometry
