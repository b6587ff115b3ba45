"""Inspection figures for one VFH-family ``Decision`` (thesis figures 4.2, 4.3, 4.4, 4.7).

Every function reads a recorded ``Decision`` after the fact, takes an ``Axes`` and
returns the artists it added:

* ``draw_window_magnitudes`` — the active window's cell magnitudes m (eq. 4.4, fig. 4.2);
* ``draw_polar_density`` — the polar histogram per sector with its threshold line(s)
  (fig. 4.3), bars coloured blocked / free;
* ``draw_sector_rose`` — blocked and free sectors on a polar axes, with the candidate
  directions, the target and the chosen direction (fig. 4.4);
* ``draw_turning_circles`` — occupied cells, the left and right turning circles of
  radius r_t, their reach r_t + r_obs and the masked sectors (fig. 4.7);
* ``draw_search_tree`` — the VFH* look-ahead tree on the map, the chosen branch in red.

``inspection_figure`` assembles all of them (2 × 3) for one decision and
``save_inspection`` writes it as a PNG; ``inspect_episode`` does so for decision
number ``step`` of a recorded ``Episode`` (a BendyRuler decision gets
``inspect_bendy.bendy_figure`` instead).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Patch, Wedge

from sonarnav.geometry import sector_width
from sonarnav.planning.bendy_ruler import BendyRulerRecord
from sonarnav.planning.histogram import turning_centres
from sonarnav.planning.records import HistogramRecord
from sonarnav.plotting.inspect_bendy import bendy_figure

FREE, BLOCKED, MASKED = "tab:green", "tab:red", "tab:orange"
TARGET, CHOSEN, CANDIDATE = "tab:blue", "black", "tab:purple"


def _sector_degrees(n_sectors: int) -> np.ndarray:
    return np.asarray(np.degrees(np.arange(n_sectors) * sector_width(n_sectors)))


def _window_extent(decision) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the active window in metres relative to the vehicle's cell."""
    r = decision.record
    h = r.histograms
    half = h.magnitudes.shape[0] / 2 * r.resolution
    return (-half, half, -half, half)


def _labelled(artists) -> list:
    """The artists that carry a legend label."""
    return [a for a in artists if a.get_label() and not a.get_label().startswith("_")]


def _ray(ax, angle: float, length: float, **style):
    (line,) = ax.plot([0, length * math.cos(angle)], [0, length * math.sin(angle)], **style)
    return line


def draw_window_magnitudes(ax, decision):
    """Fig. 4.2: cell magnitudes m = c*²(a − b d²) of the active window, vehicle at 0."""
    r = decision.record
    h = r.histograms
    m = np.ma.masked_equal(h.magnitudes.astype(float), 0.0)
    image = ax.imshow(m, origin="lower", extent=_window_extent(decision), cmap="viridis",
                      interpolation="nearest")
    colorbar = ax.figure.colorbar(image, ax=ax, shrink=0.8)
    colorbar.set_label("cell magnitude m (eq. 4.4)")
    radius = (h.magnitudes.shape[0] // 2) * r.resolution
    rim = Circle((0, 0), radius, fill=False, ls=":", color="0.4", label="d = d_max")
    ax.add_patch(rim)
    (vehicle,) = ax.plot([0], [0], "k^", ms=7, label="vehicle")
    nose = _ray(ax, r.pose.yaw, 0.5, color="black", lw=1.5)
    goal = _ray(ax, h.target_sector * sector_width(len(h.primary)), radius,
                color=TARGET, ls="--", lw=1.2, label="target direction")
    ax.set_xlim(-radius * 1.05, radius * 1.05)
    ax.set_ylim(-radius * 1.05, radius * 1.05)
    ax.set_aspect("equal")
    ax.set_xlabel("x − x_vehicle (m, east)")
    ax.set_ylabel("y − y_vehicle (m, north)")
    ax.set_title("Active window: cell magnitudes (fig. 4.2)")
    ax.legend(loc="lower left", fontsize=7)
    return [image, colorbar, rim, vehicle, nose, goal]


def draw_polar_density(ax, decision):
    """Fig. 4.3: the histogram per sector, blocked bars red, free green, thresholds."""
    r = decision.record
    h = r.histograms
    values = np.asarray(h.primary, float)
    blocked = np.asarray(h.masked, bool)
    binary = np.asarray(h.binary, bool)
    degrees = _sector_degrees(values.size)
    colours = np.where(binary, BLOCKED, np.where(blocked, MASKED, FREE))
    bars = ax.bar(degrees, values, width=360 / values.size * 0.9, color=colours)
    artists = [bars]
    thresholds = h.thresholds
    names = ["threshold"] if len(thresholds) == 1 else ["τ_low", "τ_high"]
    for value, name, style in zip(thresholds, names, ["-", "--"], strict=False):
        artists.append(ax.axhline(value, color="red", ls=style, lw=1.2,
                                  label=f"{name} = {value:g}"))
    k = values.size
    artists.append(ax.axvline(h.target_sector * 360 / k, color=TARGET, lw=1.2,
                              label="target"))
    if r.chosen_sector is not None:
        artists.append(ax.axvline(r.chosen_sector * 360 / k, color=CHOSEN, lw=1.2,
                                  ls=":", label="chosen"))
    handles = [Patch(color=BLOCKED, label="blocked"), Patch(color=FREE, label="free")]
    if np.any(blocked & ~binary):
        handles.append(Patch(color=MASKED, label="masked (turn limit)"))
    ax.legend(handles=handles + _labelled(artists[1:]), fontsize=7, loc="upper right")
    ax.set_xlim(-360 / k, 360)
    ax.set_xticks(range(0, 361, 45))
    ax.set_xlabel("sector direction (deg, map frame, CCW from east)")
    label = "smoothed density h'_k (eq. 4.6)" if len(thresholds) == 1 else \
        "primary density H^p_k (eq. 4.10)"
    ax.set_ylabel(label)
    title = "Polar obstacle density (fig. 4.3)"
    if thresholds and values.max() > 4 * max(thresholds):
        # near obstacles dwarf the thresholds: clip so the threshold lines stay readable
        ax.set_ylim(0, 4 * max(thresholds))
        title += "\n(bars clipped at 4 × the highest threshold)"
    ax.set_title(title)
    return artists


def draw_sector_rose(ax, decision):
    """Fig. 4.4 on a polar axes: blocked / free sectors, candidates, target and choice."""
    r = decision.record
    h = r.histograms
    blocked = np.asarray(h.masked, bool)
    binary = np.asarray(h.binary, bool)
    k = blocked.size
    width = sector_width(k)
    centres = np.arange(k) * width
    colours = np.where(binary, BLOCKED, np.where(blocked, MASKED, FREE))
    bars = ax.bar(centres, np.ones(k), width=width, bottom=0.0, color=colours,
                  edgecolor="white", lw=0.3, alpha=0.8)
    artists = [bars]
    for i, (c, cost) in enumerate(r.candidates):
        (line,) = ax.plot([c * width] * 2, [0, 1.25], color=CANDIDATE, lw=1.5,
                          label="candidates" if i == 0 else None)
        ax.annotate(f"{cost:.0f}", (c * width, 1.32), fontsize=7, ha="center",
                    color=CANDIDATE)
        artists.append(line)
    (target,) = ax.plot([h.target_sector * width] * 2, [0, 1.45], color=TARGET, lw=2,
                        ls="--", label="target")
    artists.append(target)
    if r.chosen_sector is not None:
        (chosen,) = ax.plot([r.chosen_sector * width] * 2, [0, 1.45], color=CHOSEN,
                            lw=2.5, label="chosen")
        artists.append(chosen)
    (heading,) = ax.plot([r.pose.yaw], [0.5], marker="^", color="black", ls="none",
                         label="vehicle yaw")
    artists.append(heading)
    ax.set_ylim(0, 1.5)
    ax.set_yticks([])
    ax.set_title("Blocked and free sectors (fig. 4.4)\n"
                 "candidate labels: cost (eq. 4.20; VFH: Δ to target)", fontsize=9)
    handles = [Patch(color=BLOCKED, label="blocked"), Patch(color=FREE, label="free"),
               Patch(color=MASKED, label="masked")]
    ax.legend(handles=handles + _labelled(artists[1:]), fontsize=7, loc="upper left",
              bbox_to_anchor=(1.05, 1.0))
    return artists


def draw_turning_circles(ax, decision):
    """Fig. 4.7: occupied cells, turning circles, their reach and the masked sectors."""
    r = decision.record
    h = r.histograms
    res = r.resolution
    occupied = h.magnitudes > 0
    x0, x1, y0, y1 = _window_extent(decision)
    image = ax.imshow(np.where(occupied, 0.0, 1.0), origin="lower", extent=(x0, x1, y0, y1),
                      cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    artists = [image]
    yaw = r.pose.yaw
    radius = (h.magnitudes.shape[0] // 2) * res
    blocked = np.asarray(h.masked, bool)
    binary = np.asarray(h.binary, bool)
    k = blocked.size
    step = 360 / k
    for i in np.flatnonzero(blocked & ~binary):
        wedge = Wedge((0, 0), radius, i * step - step / 2, i * step + step / 2,
                      color=MASKED, alpha=0.35, lw=0)
        ax.add_patch(wedge)
        artists.append(wedge)
    r_t = h.turn_radius
    if r_t is not None:
        (rx, ry), (lx, ly) = turning_centres(yaw, r_t)
        for (cx, cy), colour, side in (((lx, ly), "tab:cyan", "left"),
                                       ((rx, ry), "tab:pink", "right")):
            circle = Circle((cx, cy), max(r_t, 1e-3), fill=False, color=colour, lw=1.5,
                            label=f"{side} turning circle")
            reach = Circle((cx, cy), r_t + r.r_obs, fill=False, color=colour, lw=1,
                           ls="--", label=f"{side} reach r_t + r_obs")
            ax.add_patch(circle)
            ax.add_patch(reach)
            artists += [circle, reach]
        left, right = h.limits
        artists.append(_ray(ax, yaw + math.pi, radius, color="0.5", lw=1, ls="--",
                            label="φ_b (behind)"))
        if left < math.pi:
            artists.append(_ray(ax, yaw + left, radius, color="tab:cyan", lw=2,
                                label="φ_l (left limit)"))
        if right < math.pi:
            artists.append(_ray(ax, yaw - right, radius, color="tab:pink", lw=2,
                                label="φ_r (right limit)"))
        title = f"Turning circles, r_t = {r_t:.2f} m (fig. 4.7)"
    else:
        title = "No turning mask (VFH)"
    vehicle = Circle((0, 0), r.r_obs, fill=False, color="black", ls=":",
                     label="r_obs around vehicle")
    ax.add_patch(vehicle)
    artists += [vehicle, _ray(ax, yaw, 0.6, color="black", lw=2, label="heading")]
    artists.append(Patch(color=MASKED, alpha=0.35, label="masked sectors"))
    ax.legend(handles=_labelled(artists[1:]), fontsize=7, loc="lower left")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x − x_vehicle (m, east)")
    ax.set_ylabel("y − y_vehicle (m, north)")
    ax.set_title(title)
    return artists


def draw_search_tree(ax, decision):
    """The VFH* look-ahead tree on the map: edges grey, goal nodes dots, the chosen
    branch red; nothing but a note when no search ran."""
    search = decision.record.search
    artists = []
    if search is None or not search.tree:
        text = ax.text(0.5, 0.92, "no look-ahead search in this decision\n(VFH and VFH+ "
                       "never search; VFH* only when the line to the target is blocked)",
                       transform=ax.transAxes, ha="center", va="top", fontsize=8,
                       bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.6"})
        return [text]
    tree = search.tree
    xy = np.array([(n.pose.x, n.pose.y) for n in tree])
    for n in tree[1:]:
        p = tree[n.parent].pose
        (edge,) = ax.plot([p.x, n.pose.x], [p.y, n.pose.y], color="0.45", lw=0.8)
        artists.append(edge)
    goals = np.array([n.goal for n in tree])
    artists.append(ax.scatter(xy[goals, 0], xy[goals, 1], s=10, color="tab:blue",
                              zorder=5, label="goal-depth nodes"))
    braked = np.array([n.braked for n in tree])
    if braked.any():
        artists.append(ax.scatter(xy[braked, 0], xy[braked, 1], s=18, marker="s",
                                  color="tab:orange", zorder=5, label="braked nodes"))
    path = list(search.path)
    if path:
        (branch,) = ax.plot(xy[path, 0], xy[path, 1], color="red", lw=2, zorder=6,
                            label="chosen branch")
        artists.append(branch)
    (root,) = ax.plot([xy[0, 0]], [xy[0, 1]], "k^", ms=7, zorder=7, label="vehicle")
    artists.append(root)
    return artists


def draw_route(ax, decision, geometry=None) -> list:
    """The global layer of ``vfh-star-global`` (a ``RouteRecord``): the cells its cost map
    blocks (shaded, when the certainty grid's ``geometry`` is given), the route to its
    target and the sub-goal handed to VFH*; nothing for other planners."""
    record = decision.record
    route = getattr(record, "route", None)
    if route is None:
        return []
    artists = []
    if geometry is not None and route.cost.shape == geometry.shape:
        blocked = np.ma.masked_where(np.isfinite(route.cost), np.ones(geometry.shape))
        artists.append(ax.imshow(blocked, origin="lower", cmap="Reds", vmin=0, vmax=2,
                                 alpha=0.35, extent=geometry.extent,
                                 interpolation="nearest", zorder=2))
    (line,) = ax.plot(route.path[:, 0], route.path[:, 1], color="tab:purple", lw=1.6,
                      zorder=4, label="route" + ("" if route.reachable else
                                                 " (goal out of reach: nearest cell)"))
    artists.append(line)
    if record.subgoal is not None:
        (sub,) = ax.plot([record.subgoal[0]], [record.subgoal[1]], marker="*", ms=13,
                         color="gold", mec="k", ls="none", zorder=8, label="sub-goal")
        artists.append(sub)
    return artists


def _summary(ax, decision, planner_name: str, compute_s: float | None):
    r = decision.record
    h = r.histograms
    c = decision.command
    k = len(h.primary)
    lines = [f"planner: {planner_name or '?'}",
             f"pose: x={r.pose.x:.2f} m, y={r.pose.y:.2f} m, "
             f"yaw={math.degrees(r.pose.yaw):.0f}°",
             f"command: heading {math.degrees(c.heading):.1f}°, speed {c.speed:.2f} m/s",
             f"target sector {h.target_sector:.1f} ({h.target_sector * 360 / k:.0f}°)",
             f"trapped: {decision.trapped}   searched: {decision.searched}",
             "compute time: " + ("?" if compute_s is None else f"{compute_s * 1e3:.2f} ms"),
             "candidates (sector, cost):"]
    lines += [f"   {s:5.1f} ({s * 360 / k:5.1f}°)  {g:7.1f}" for s, g in r.candidates[:8]]
    if r.search is not None:
        lines.append(f"search tree: {len(r.search.tree)} nodes, "
                     f"{sum(n.expanded for n in r.search.tree)} expanded")
    route = getattr(r, "route", None)
    if route is not None:
        lines += [f"route: {route.length_m:.1f} m to ({route.target[0]:.2f}, "
                  f"{route.target[1]:.2f})" + ("" if route.reachable else
                                                " — goal out of reach"),
                  f"replanned: {r.replanned} ({r.reason or 'route kept'}), "
                  f"narrow passage: {r.narrow}",
                  f"recovery: {r.recovery or 'none running'} "
                  f"({r.recoveries} this flight)"]
    ax.axis("off")
    return [ax.text(0.0, 1.0, "\n".join(lines), va="top", family="monospace", fontsize=8,
                    transform=ax.transAxes)]


def inspection_figure(decision, *, counts=None, geometry=None, grid_config=None,
                      planner_name: str = "", title: str | None = None,
                      compute_s: float | None = None, trace=None, t_s: float | None = None):
    """2 × 3 figure of one VFH-family decision (its ``record`` a ``HistogramRecord``):
    figs. 4.2, 4.3, 4.4, 4.7, the search tree and a summary. ``counts``/``geometry``/
    ``grid_config`` (optional) draw the certainty map under the search tree;
    ``compute_s`` is the decision's wall time (s), shown in the summary; a ``trace``
    flown on an estimated pose adds the believed and the true path up to ``t_s``
    (``flight.draw_believed``)."""
    fig = Figure(figsize=(16, 10), layout="constrained")
    axes = [fig.add_subplot(2, 3, 1), fig.add_subplot(2, 3, 2),
            fig.add_subplot(2, 3, 3, projection="polar"), fig.add_subplot(2, 3, 4),
            fig.add_subplot(2, 3, 5), fig.add_subplot(2, 3, 6)]
    draw_window_magnitudes(axes[0], decision)
    draw_polar_density(axes[1], decision)
    draw_sector_rose(axes[2], decision)
    draw_turning_circles(axes[3], decision)
    tree_ax = axes[4]
    r = decision.record
    h = r.histograms
    if counts is not None and geometry is not None and grid_config is not None:
        from sonarnav.plotting.flight import draw_certainty

        draw_certainty(tree_ax, counts, geometry, grid_config)
    span = 2.0 * (h.magnitudes.shape[0] // 2) * r.resolution
    pose = r.pose
    if trace is not None:
        from sonarnav.plotting.flight import draw_believed

        draw_believed(tree_ax, trace, t_s)
    draw_search_tree(tree_ax, decision)
    if r.search is None:
        tree_ax.plot([pose.x], [pose.y], "k^", ms=7, label="vehicle")
    routed = bool(draw_route(tree_ax, decision, geometry))
    tree_ax.plot([r.goal[0]], [r.goal[1]], "rs", ms=7,
                 label="VFH* target (the sub-goal)" if routed else "goal")
    tree_ax.set_xlim(pose.x - span / 1.6, pose.x + span / 1.6)
    tree_ax.set_ylim(pose.y - span / 1.6, pose.y + span / 1.6)
    tree_ax.set_aspect("equal")
    tree_ax.set_xlabel("x (m, east)")
    tree_ax.set_ylabel("y (m, north)")
    tree_ax.set_title("VFH* look-ahead tree" + (", route and blocked cells" if routed else "")
                      + " on the certainty map")
    handles, _ = tree_ax.get_legend_handles_labels()
    if handles:
        tree_ax.legend(fontsize=7, loc="lower left")
    _summary(axes[5], decision, planner_name, compute_s)
    if title:
        fig.suptitle(title)
    return fig


def save_inspection(decision, path: str | Path, *, dpi: int = 100, **kwargs) -> Path:
    """Write ``inspection_figure(decision, **kwargs)`` to ``path`` (PNG)."""
    from sonarnav.plotting.flight import save_figure

    return save_figure(inspection_figure(decision, **kwargs), path, dpi=dpi)


def inspect_episode(episode, step: int, path: str | Path, *, planner_name: str = "",
                    dpi: int = 100) -> Path:
    """Save the inspection figure of decision number ``step`` of a recorded episode,
    over the latest certainty snapshot taken at or before that decision (on an estimated
    pose: with the believed and the true path up to it)."""
    trace = episode.trace
    if trace is None:
        raise ValueError("inspect_episode needs an episode recorded with record=True")
    if not 0 <= step < len(trace.decisions):
        raise ValueError(f"step must be in [0, {len(trace.decisions) - 1}], got {step!r}")
    entry = trace.decisions[step]
    t, decision = entry.t_s, entry.decision
    if not isinstance(decision.record, HistogramRecord | BendyRulerRecord):
        raise ValueError(f"decision {step} carries no polar histogram or probes (planner "
                         f"{planner_name or 'unknown'}); use vfh, vfh-plus, vfh-star or "
                         "bendy-ruler")
    earlier = [s for s in trace.snapshots if s.t_s <= t + 1e-9]
    counts = earlier[-1].counts if earlier else episode.grid.counts
    title = f"{planner_name or 'planner'} — decision {step} at t = {t:.1f} s"
    build = bendy_figure if isinstance(decision.record, BendyRulerRecord) else \
        inspection_figure
    from sonarnav.plotting.flight import save_figure

    figure = build(decision, counts=counts, geometry=episode.grid.geometry,
                   grid_config=episode.grid.config, planner_name=planner_name,
                   title=title, compute_s=entry.compute_s, trace=trace, t_s=t)
    return save_figure(figure, path, dpi=dpi)
