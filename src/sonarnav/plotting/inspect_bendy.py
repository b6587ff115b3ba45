"""Inspection figure of one BendyRuler ``Decision`` (``planning.bendy_ruler``).

* ``draw_probes`` — the step-1 probes on the map from the vehicle, coloured by margin
  (clear of OA_MARGIN_MAX, positive, touching), the step-2 probes of the bearing chosen
  and the bearing flown;
* ``draw_margins`` — the step-1 margin of each bearing against its bearing, with the
  OA_MARGIN_MAX line;
* ``bendy_figure`` assembles both and a summary for one decision.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from sonarnav.planning.bendy_ruler import BendyRulerRecord

CLEAR, POSITIVE, TOUCHING = "tab:green", "tab:orange", "tab:red"


def _colours(margins: np.ndarray, margin_max: float) -> list[str]:
    return [CLEAR if m > margin_max else POSITIVE if m > 0 else TOUCHING for m in margins]


def _chosen_row(record: BendyRulerRecord) -> int | None:
    """The row of ``step2_from`` whose bearing was flown (None: no two-step bearing)."""
    if record.chosen is None or record.mode not in ("direct", "two-step"):
        return None
    rows = np.flatnonzero(np.isclose(record.bearings[record.step2_from], record.chosen))
    return int(rows[0]) if rows.size else None


def draw_probes(ax, decision):
    """Step-1 probes from the vehicle (green: margin > OA_MARGIN_MAX, orange: positive,
    red: touching), step 2 from the end of the bearing flown, the bearing flown in black
    and the goal; map frame (m)."""
    r: BendyRulerRecord = decision.record
    x, y, length = r.pose.x, r.pose.y, r.lookahead_m
    artists = []
    ends = np.column_stack((x + length * np.cos(r.bearings), y + length * np.sin(r.bearings)))
    for (ex, ey), colour in zip(ends, _colours(r.margins, r.margin_max_m), strict=True):
        (line,) = ax.plot([x, ex], [y, ey], color=colour, lw=0.8, alpha=0.8)
        artists.append(line)
    row = _chosen_row(r)
    if row is not None:
        sx, sy = ends[r.step2_from[row]]
        reach = r.step2_lengths[row]
        for bearing, colour in zip(r.step2_bearings[row],
                                   _colours(r.step2_margins[row], r.margin_max_m),
                                   strict=True):
            (line,) = ax.plot([sx, sx + reach * math.cos(bearing)],
                              [sy, sy + reach * math.sin(bearing)], color=colour, lw=1.4,
                              ls="--")
            artists.append(line)
    if r.chosen is not None:
        (line,) = ax.plot([x, x + length * math.cos(r.chosen)],
                          [y, y + length * math.sin(r.chosen)], color="black", lw=2.2,
                          label=f"flown ({r.mode})")
        artists.append(line)
    artists += ax.plot([x], [y], "k^", ms=7, label="vehicle")
    artists += ax.plot([r.goal[0]], [r.goal[1]], "rs", ms=7, label="goal")
    return artists


def draw_margins(ax, decision):
    """Step-1 margin (m) of every probed bearing (°, map frame), OA_MARGIN_MAX dashed,
    the bearing flown marked."""
    r: BendyRulerRecord = decision.record
    degrees = np.degrees(r.bearings)
    order = np.argsort(degrees)
    finite = np.where(np.isfinite(r.margins), r.margins, np.nan)
    top = np.nanmax(finite) if np.isfinite(finite).any() else r.margin_max_m
    shown = np.where(np.isfinite(r.margins), r.margins, max(top, r.margin_max_m) * 1.2)
    bars = ax.bar(degrees[order], shown[order], width=4.5,
                  color=np.array(_colours(r.margins, r.margin_max_m))[order])
    artists = [bars, ax.axhline(r.margin_max_m, color="0.3", ls="--",
                                label="OA_MARGIN_MAX (r_buffer)")]
    if r.chosen is not None:
        artists.append(ax.axvline(math.degrees(r.chosen), color="black", lw=1.5,
                                  label="flown"))
    ax.set_xlabel("bearing (°, map frame)")
    ax.set_ylabel("step-1 margin (m)")
    ax.set_title(f"margins of the step-1 probes (L_1 = {r.lookahead_m:.2f} m)")
    ax.legend(fontsize=7)
    return artists


def bendy_figure(decision, *, counts=None, geometry=None, grid_config=None,
                 planner_name: str = "", title: str | None = None,
                 compute_s: float | None = None, trace=None, t_s: float | None = None):
    """1 × 3 figure of one BendyRuler decision: the probes on the certainty map (when
    ``counts``/``geometry``/``grid_config`` are given), the margins and a summary; a
    ``trace`` flown on an estimated pose adds the believed and the true path up to
    ``t_s``."""
    fig = Figure(figsize=(16, 5.5), layout="constrained")
    map_ax, margin_ax, text_ax = (fig.add_subplot(1, 3, i) for i in (1, 2, 3))
    r: BendyRulerRecord = decision.record
    if counts is not None and geometry is not None and grid_config is not None:
        from sonarnav.plotting.flight import draw_certainty

        draw_certainty(map_ax, counts, geometry, grid_config)
    if trace is not None:
        from sonarnav.plotting.flight import draw_believed

        draw_believed(map_ax, trace, t_s)
    draw_probes(map_ax, decision)
    span = 2.2 * r.lookahead_m + 0.5
    map_ax.set_xlim(r.pose.x - span, r.pose.x + span)
    map_ax.set_ylim(r.pose.y - span, r.pose.y + span)
    map_ax.set_aspect("equal")
    map_ax.set_title("BendyRuler probes on the certainty map")
    map_ax.legend(fontsize=7, loc="lower left")
    draw_margins(margin_ax, decision)
    c = decision.command
    lines = [f"planner: {planner_name or '?'}",
             f"pose: x={r.pose.x:.2f} m, y={r.pose.y:.2f} m, "
             f"yaw={math.degrees(r.pose.yaw):.0f}°",
             f"command: heading {math.degrees(c.heading):.1f}°, speed {c.speed:.2f} m/s",
             f"mode: {r.mode}   trapped: {decision.trapped}",
             f"resisted a bearing change: {r.resisted}"
             + ("" if r.previous_margin is None else
                f" (previous margin {r.previous_margin:.2f} m)"),
             f"probes clearing the margin: {r.step2_from.size} of {r.bearings.size}",
             "compute time: " + ("?" if compute_s is None else f"{compute_s * 1e3:.2f} ms")]
    text_ax.axis("off")
    text_ax.text(0.0, 1.0, "\n".join(lines), va="top", family="monospace", fontsize=9,
                 transform=text_ax.transAxes)
    if title:
        fig.suptitle(title)
    return fig
