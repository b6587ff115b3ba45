"""Animations of a flight: ``FlightAnimator`` records frames as the episode flies and
writes a GIF (Pillow) or an MP4 (ffmpeg from ``imageio-ffmpeg``, the optional extra
``sonarnav[video]``) when it closes.

Each frame has three panels: the truth with the path so far, the latest beam of each
sonar, the goal and the vehicle; the certainty map as it fills in; and the polar
histogram of the latest decision on a polar axes in the ``map`` frame (bars blocked red,
masked orange, free green, thresholds as circles, the target dashed, the chosen direction
black). Drawing is headless: plain ``Figure`` objects on the Agg renderer, no pyplot.

The number of frames is bounded: frames are kept every ``1 / fps`` simulated seconds, and
whenever more than ``2·max_frames`` have been kept every other one is dropped (and the
interval doubled), so memory stays bounded however long the flight; at the end at most
``max_frames`` evenly spaced frames (always including the last) are written, played at
``fps``. The title says how much faster than real time the animation plays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle
from PIL import Image

from sonarnav.config import Config
from sonarnav.geometry import sector_width
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.plotting.flight import (
    BEAM_COLOURS,
    beam_outline,
    certainty_colorbar,
    certainty_legend,
    draw_certainty,
    draw_goal,
    draw_world,
)
from sonarnav.plotting.inspect import BLOCKED, CHOSEN, FREE, MASKED, TARGET
from sonarnav.recording import DecisionRecord
from sonarnav.sensing.sonar import Beam
from sonarnav.types import Belief, Reading, VehicleState

FORMATS = (".gif", ".mp4")


class AnimationError(ValueError):
    """An animation that cannot be written: unknown format, missing extra, bad setting."""


@dataclass(frozen=True)
class Frame:
    """What one frame shows: time ``t_s`` (s), the vehicle ``state``, how many path
    samples ``path_len`` had been flown, a copy of the certainty ``counts``, the latest
    ``readings`` (one per sonar) and the latest ``decision`` (or None)."""

    t_s: float
    state: VehicleState
    path_len: int
    counts: np.ndarray
    readings: tuple[Reading, ...]
    decision: DecisionRecord | None


def _require_ffmpeg() -> None:
    try:  # optional extra: only for MP4
        import imageio_ffmpeg
    except ImportError:
        raise AnimationError("an MP4 animation needs the optional video extra: pip install "
                             "'sonarnav[video]' (or write a .gif)") from None
    imageio_ffmpeg.get_ffmpeg_exe()


class FlightAnimator:
    """A ``Recorder`` that writes the flight as an animation to ``path`` on ``close``.

    Parameters
    ----------
    path : str or Path
        ``.gif`` or ``.mp4`` (parents created).
    world : World
        Ground truth (left panel).
    goal : (float, float)
        The goal (m).
    config : Config
        The episode's parameters (physics step, sonar beam, vehicle radius, tolerance).
    planner_name : str
        Shown in the title.
    fps : float
        Frames per second of the animation (1 … 60); also frames per simulated second
        kept before subsampling.
    max_frames : int
        Most frames written (≥ 2).
    dpi : int
        Resolution of a frame (dots per inch; the figure is 12 × 5 in: 1200 × 500 pixels
        at the default 100).
    progress : bool
        Show a progress bar (on a terminal) while frames are drawn.
    """

    def __init__(self, path: str | Path, world, goal: tuple[float, float], config: Config,
                 *, planner_name: str = "", fps: float = 10.0, max_frames: int = 120,
                 dpi: int = 100, progress: bool = True) -> None:
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in FORMATS:
            raise AnimationError(f"an animation is a .gif or .mp4 file, got {str(path)!r}")
        if not (math.isfinite(fps) and 1 <= fps <= 60):
            raise AnimationError(f"animation fps must be in [1, 60], got {fps!r}")
        if max_frames < 2:
            raise AnimationError(f"animation max_frames must be >= 2, got {max_frames!r}")
        if suffix == ".mp4":
            _require_ffmpeg()
        self.world, self.goal, self.config = world, goal, config
        self.planner_name, self.fps, self.max_frames = planner_name, fps, max_frames
        self.dpi, self.progress = dpi, progress
        self.beam = Beam.from_config(config.sonar)
        self.every = max(1, round(1.0 / (fps * config.sim.physics_dt_s)))
        self.frames: list[Frame] = []
        self.path_xy: list[tuple[float, float]] = []
        self._readings: dict[str, Reading] = {}
        self._decision: DecisionRecord | None = None
        self._last: tuple[int, float, VehicleState, CertaintyGrid] | None = None

    # ------------------------------------------------------------------ recording

    def _keep(self, t_s: float, state: VehicleState, grid: CertaintyGrid) -> None:
        self.frames.append(Frame(t_s, state, len(self.path_xy), grid.counts.copy(),
                                 tuple(self._readings.values()), self._decision))

    def on_tick(self, tick: int, t_s: float, state: VehicleState, belief: Belief,
                grid: CertaintyGrid) -> None:
        self.path_xy.append((state.x, state.y))
        self._last = (tick, t_s, state, grid)
        if tick % self.every == 0:
            self._keep(t_s, state, grid)
            if len(self.frames) > 2 * self.max_frames:
                self.frames = self.frames[::2]
                self.every *= 2

    def on_reading(self, reading: Reading) -> None:
        self._readings[reading.sonar] = reading

    def on_decision(self, record: DecisionRecord) -> None:
        self._decision = record

    def close(self, outcome: str) -> None:
        """Keep the final frame and write the animation."""
        if self._last is None:
            return
        tick, t_s, state, grid = self._last
        if tick % self.every != 0:
            self._keep(t_s, state, grid)
        picks = np.unique(np.linspace(0, len(self.frames) - 1,
                                      min(self.max_frames, len(self.frames))).round().astype(int))
        self.write([self.frames[i] for i in picks], outcome)

    # ------------------------------------------------------------------ drawing

    def write(self, frames: list[Frame], outcome: str) -> Path:
        """Draw ``frames`` and write them to ``self.path``; returns the path."""
        # lazy: tqdm only once frames are drawn
        from tqdm import tqdm

        span = frames[-1].t_s - frames[0].t_s
        speedup = span / max(len(frames) - 1, 1) * self.fps
        scene = _Scene(self, outcome, speedup)
        canvas = FigureCanvasAgg(scene.fig)
        images = []
        for i, frame in enumerate(tqdm(frames, desc=f"animation {self.path.name}",
                                       unit="frame", leave=False,
                                       disable=True if not self.progress else None)):
            scene.show(frame)
            canvas.draw()
            images.append(np.asarray(canvas.buffer_rgba())[:, :, :3].copy())
            if i == 0:  # the layout of the first frame serves them all (and is slow)
                scene.fig.set_layout_engine("none")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.suffix.lower() == ".gif":
            _write_gif(self.path, images, self.fps)
        else:
            _write_mp4(self.path, images, self.fps)
        return self.path


def _write_gif(path: Path, images: list[np.ndarray], fps: float) -> None:
    """An endlessly looping GIF of RGB ``images`` (each (H, W, 3) uint8) at ``fps``."""
    frames = [Image.fromarray(image).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
              for image in images]
    frames[0].save(path, save_all=True, append_images=frames[1:], loop=0,
                   duration=round(1000 / fps), optimize=True)


def _write_mp4(path: Path, images: list[np.ndarray], fps: float) -> None:
    """An H.264 MP4 of RGB ``images`` (even width and height) at ``fps``."""
    import imageio_ffmpeg  # checked by FlightAnimator: the optional video extra

    height, width = images[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps,
                                         codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=2)
    writer.send(None)
    for image in images:
        writer.send(np.ascontiguousarray(image))
    writer.close()


class _Scene:
    """The figure of an animation and the artists each frame updates."""

    def __init__(self, animator: FlightAnimator, outcome: str, speedup: float) -> None:
        self.animator, self.outcome, self.speedup = animator, outcome, speedup
        config, world, goal = animator.config, animator.world, animator.goal
        self.path_xy = np.array(animator.path_xy, dtype=float).reshape(-1, 2)
        # a whole, even number of pixels each way: what H.264 needs
        dpi = animator.dpi
        self.fig = Figure(figsize=(2 * round(6.0 * dpi) / dpi, 2 * round(2.5 * dpi) / dpi),
                          layout="constrained", dpi=dpi)
        truth = self.fig.add_subplot(1, 3, 1)
        certainty = self.fig.add_subplot(1, 3, 2)
        self.polar = self.fig.add_subplot(1, 3, 3)
        draw_world(truth, world)
        draw_goal(truth, goal, config.sim.goal_tolerance_m)
        (self.path_line,) = truth.plot([], [], color="tab:red", lw=1.4, label="path")
        self.beams = {}
        for sonar, colour in BEAM_COLOURS.items():
            patch = Polygon(np.zeros((3, 2)), closed=True, alpha=0.3, facecolor=colour,
                            edgecolor=colour, zorder=4, visible=False)
            truth.add_patch(patch)
            self.beams[sonar] = patch
        radius = config.vehicle.radius_m
        self.disc = Circle((0.0, 0.0), radius, fill=False, color="black", lw=1.2, zorder=6,
                           label="vehicle")
        truth.add_patch(self.disc)
        (self.nose,) = truth.plot([], [], color="black", lw=1.2, zorder=6)
        # the vehicle's map as the simulator built it (a planner may map on cells of its own)
        grid = (animator._last[3] if animator._last is not None
                else CertaintyGrid.for_world(world, config))
        (self.image,) = draw_certainty(certainty, grid.counts, grid.geometry, grid.config)
        x0, x1, y0, y1 = world.geometry.extent
        certainty.set_xlim(x0, x1)
        certainty.set_ylim(y0, y1)
        (self.map_path,) = certainty.plot([], [], color="tab:red", lw=0.8, alpha=0.6)
        draw_goal(certainty, goal, config.sim.goal_tolerance_m)
        self.certainty_ax = certainty
        certainty_colorbar(self.fig, self.image, certainty, grid.config, shrink=0.7)
        beams = [Rectangle((0, 0), 1, 1, facecolor=colour, alpha=0.3, edgecolor=colour,
                           label=f"{sonar} sonar") for sonar, colour in BEAM_COLOURS.items()]
        drawn = dict(zip(*truth.get_legend_handles_labels()[::-1], strict=True))
        self.fig.legend(handles=[drawn["path"], drawn["vehicle"], *beams, drawn["goal"],
                                 *certainty_legend()],
                        loc="outside lower center", ncol=8, fontsize=8, frameon=False)
        self._polar_setup()

    def _polar_setup(self) -> None:
        ax = self.polar
        self.rose = PolyCollection([], edgecolors="white", linewidths=0.3)
        ax.add_collection(self.rose)
        circle = np.linspace(0.0, 2 * math.pi, 73)
        self.unit_circle = np.stack([np.cos(circle), np.sin(circle)], 1)
        self.threshold_lines = [ax.plot([], [], color="red", lw=1.0, ls=style,
                                        label=label)[0]
                                for style, label in (("-", "τ_low (VFH: τ)"), ("--", "τ_high"))]
        (self.target,) = ax.plot([], [], color=TARGET, lw=1.5, ls="--", label="target")
        (self.chosen,) = ax.plot([], [], color=CHOSEN, lw=2.0, label="chosen")
        (self.yaw,) = ax.plot([], [], marker="^", color="black", ls="none",
                              label="vehicle yaw")
        ax.set_aspect("equal")
        ax.set_xlim(-1.05, 1.05)
        ax.set_ylim(-1.05, 1.05)
        ax.set_xticks([])
        ax.set_yticks([])
        for angle, label in ((0, "E"), (90, "N"), (180, "W"), (270, "S")):
            ax.annotate(label, (0.98 * math.cos(math.radians(angle)),
                                0.98 * math.sin(math.radians(angle))),
                        ha="center", va="center", fontsize=8, color="0.4")
        ax.legend(fontsize=7, loc="lower left", framealpha=0.8)
        self.polar_title = ax.set_title("", fontsize=9)

    def show(self, frame: Frame) -> None:
        """Update every artist to ``frame``."""
        s, config = frame.state, self.animator.config
        path = self.path_xy[:frame.path_len + 1]
        self.path_line.set_data(path[:, 0], path[:, 1])
        self.map_path.set_data(path[:, 0], path[:, 1])
        latest = {r.sonar: r for r in frame.readings}
        for sonar, patch in self.beams.items():
            reading = latest.get(sonar)
            patch.set_visible(reading is not None)
            if reading is not None:
                patch.set_xy(beam_outline(reading, self.animator.beam))
                patch.set_alpha(0.3 if math.isfinite(reading.range_m) else 0.1)
        self.disc.center = (s.x, s.y)
        reach = 1.6 * config.vehicle.radius_m
        self.nose.set_data([s.x, s.x + reach * math.cos(s.yaw)],
                           [s.y, s.y + reach * math.sin(s.yaw)])
        self.image.set_data(frame.counts)
        self.certainty_ax.set_title(f"certainty map at {frame.t_s:.1f} s")
        self._show_histogram(frame)
        self.fig.suptitle(f"{self.animator.world.name} — {self.animator.planner_name}: "
                          f"t = {frame.t_s:5.1f} s (×{self.speedup:.1f}), "
                          f"{self.outcome} at the end")

    def _show_histogram(self, frame: Frame) -> None:
        """The primary histogram as a rose of sector wedges, map frame (east right,
        north up), radius h_k / (4·highest threshold), clipped at 1."""
        record = None if frame.decision is None else frame.decision.decision.record
        histograms = getattr(record, "histograms", None)
        if record is None or histograms is None:
            self.rose.set_verts([])
            self.polar_title.set_text("polar histogram: no decision yet" if frame.decision
                                      is None else "this planner keeps no polar histogram")
            return
        values = np.asarray(histograms.primary, float)
        binary = np.asarray(histograms.binary, bool)
        masked = np.asarray(histograms.masked, bool)
        top = 4.0 * max(max(histograms.thresholds), 1e-9)
        width = sector_width(values.size)
        arc = np.linspace(-0.45 * width, 0.45 * width, 5)
        radius = np.minimum(values / top, 1.0)
        theta = np.arange(values.size)[:, None] * width + arc[None, :]
        wedges = np.concatenate([np.zeros((values.size, 1, 2)), np.stack(
            [radius[:, None] * np.cos(theta), radius[:, None] * np.sin(theta)], -1)], 1)
        self.rose.set_verts(list(wedges))
        self.rose.set_facecolor([BLOCKED if b else MASKED if m else FREE
                                 for b, m in zip(binary, masked, strict=True)])
        for line, value in zip(self.threshold_lines, (*histograms.thresholds, None),
                               strict=False):
            line.set_visible(value is not None)
            if value is not None:
                ring = self.unit_circle * value / top
                line.set_data(ring[:, 0], ring[:, 1])
        target = histograms.target_sector * width
        self.target.set_data([0, math.cos(target)], [0, math.sin(target)])
        chosen = record.chosen_sector
        self.chosen.set_data(([], []) if chosen is None else
                             ([0, math.cos(chosen * width)], [0, math.sin(chosen * width)]))
        yaw = frame.state.yaw
        self.yaw.set_data([0.5 * math.cos(yaw)], [0.5 * math.sin(yaw)])
        self.polar_title.set_text("polar histogram of the latest decision\n"
                                  "(radius: h / 4 × highest threshold, clipped)")
