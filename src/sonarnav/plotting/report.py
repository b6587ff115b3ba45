"""Monte Carlo report figures: the flown paths of each planner over each course (thesis
fig. 5.13 with paths) and success rates with 95 % Wilson interval bars; ``write_report``
writes them with the markdown report, JSON summary, episode CSV and parameters."""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path

import numpy as np
import yaml
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from sonarnav.evaluation.store import ResultStore
from sonarnav.evaluation.summary import (
    display_name,
    markdown_report,
    summarize,
    thesis_reference,
    world_order,
)
from sonarnav.plotting.flight import OUTCOME_COLOURS, save_figure
from sonarnav.world import World, load_world

OUTCOME_LABELS = {"reached": "reached the goal", "collision": "collision",
                  "timeout": "time limit", "trapped": "trapped (no progress)",
                  "failsafe": "landed by the fail-safe", "error": "error"}


def draw_course_paths(ax, world, rows: list[dict], paths: dict):
    """One course: obstacles in dark grey, every episode's path coloured by its outcome,
    starts as hollow circles, goals as stars, and a cross where a failed flight ended.

    ``rows`` are episode rows of one planner on this world; ``paths`` maps
    ``(planner, task_id, run)`` to ``[[x, y], …]`` (m). Returns the artists added.
    """
    artists = []
    if world is not None:
        artists.append(ax.imshow(np.where(world.occupied, 0.25, 1.0), cmap="gray", vmin=0,
                                 vmax=1, origin="lower", extent=world.geometry.extent,
                                 interpolation="nearest"))
        x0, x1, y0, y1 = world.geometry.extent
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    # successes first, thin; failures on top, so that what went wrong stands out
    for row in sorted(rows, key=lambda r: r["outcome"] != "reached"):
        colour = OUTCOME_COLOURS.get(row["outcome"], "black")
        failed = row["outcome"] != "reached"
        xy = paths.get((row["planner"], row["task_id"], row["run"]))
        if xy:
            xy = np.asarray(xy)
            artists += ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.2 if failed else 0.8,
                               alpha=0.9 if failed else 0.6)
            if failed:
                artists += ax.plot(xy[-1, 0], xy[-1, 1], "x", color=colour, ms=7, mew=2)
        artists += ax.plot(row["start_x"], row["start_y"], "o", mfc="none", mec=colour, ms=4)
        artists += ax.plot(row["goal_x"], row["goal_y"], "*", color=colour, ms=7,
                           mec="black", mew=0.4)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)
    return artists


def paths_figure(worlds: dict, rows: list[dict], paths: dict, *, max_worlds: int = 6):
    """Grid of panels, one row per planner and one column per course (at most
    ``max_worlds``, in sorted order), each titled with its success count.

    ``worlds`` maps a world label to its ``World`` (or None to draw paths only).
    """
    planners = sorted({r["planner"] for r in rows})
    labels = world_order({r["world"] for r in rows})[:max_worlds]
    n_rows, n_cols = len(planners), len(labels)
    panel = min(4.2, 16 / n_cols)
    fig_width = max(panel * n_cols + 0.5, 8.0)
    fig = Figure(figsize=(fig_width, panel * n_rows + 1.4), layout="constrained")
    axes = np.atleast_2d(fig.subplots(n_rows, n_cols, squeeze=False))
    for i, planner in enumerate(planners):
        for j, label in enumerate(labels):
            mine = [r for r in rows if r["planner"] == planner and r["world"] == label]
            ax = axes[i, j]
            draw_course_paths(ax, worlds.get(label), mine, paths)
            k = sum(r["outcome"] == "reached" for r in mine)
            ax.set_title(f"{display_name(planner)} · {label}: {k}/{len(mine)} reached", fontsize=9)
            if j == 0:
                ax.set_ylabel("y (m)")
            if i == n_rows - 1:
                ax.set_xlabel("x (m)")
    handles = [Line2D([], [], color=OUTCOME_COLOURS[o], lw=2, label=OUTCOME_LABELS[o])
               for o in OUTCOME_LABELS if any(r["outcome"] == o for r in rows)]
    handles += [Line2D([], [], ls="", marker="o", mfc="none", mec="black", label="start"),
                Line2D([], [], ls="", marker="*", color="grey", mec="black", ms=9,
                       label="goal"),
                Line2D([], [], ls="", marker="x", color="black", mew=2,
                       label="where a failed flight ended")]
    fig.legend(handles=handles, loc="outside lower center", fontsize=9, frameon=False,
               ncols=min(len(handles), max(2, int(fig_width / 2.4))))
    total = len({r["world"] for r in rows})
    more = f" (first {n_cols} of {total} worlds)" if total > n_cols else ""
    fig.suptitle(f"Flown paths, one row per planner, one column per course{more}\n"
                 "(obstacles dark grey; colour = how the episode ended)", fontsize=11)
    return fig


def success_figure(summary: dict, *, max_worlds: int = 12, reference: dict | None = None):
    """Success rate (%) per course and overall, one bar per planner, with 95 % Wilson
    interval bars and ``k/n`` above each bar.

    ``reference`` (optional) maps planner → {world: rate in [0, 1]} drawn as black ticks,
    e.g. the thesis's Table 5.1. Per-course groups are drawn only for at most
    ``max_worlds`` courses; otherwise only the overall group.
    """
    planners = list(summary["planners"])
    worlds = world_order({w for p in summary["planners"].values() for w in p["per_world"]})
    groups = ([*worlds] if len(worlds) <= max_worlds else []) + ["all"]
    names = [*groups[:-1], "all courses"]
    fig = Figure(figsize=(max(6.0, 1.1 * len(groups) * len(planners) + 2), 4.6),
                 layout="constrained")
    ax = fig.subplots()
    width = 0.8 / len(planners)
    colours = ["tab:orange", "tab:blue", "tab:green", "tab:purple", "tab:red"]
    ref_label: str | None = "thesis Table 5.1"
    for i, planner in enumerate(planners):
        stats = summary["planners"][planner]
        cells = [stats if g == "all" else stats["per_world"].get(g) for g in groups]
        x = np.arange(len(groups)) + (i - (len(planners) - 1) / 2) * width
        rate = np.array([100 * c["success_rate"] if c else np.nan for c in cells])
        lo = np.array([100 * c["ci95"][0] if c else np.nan for c in cells])
        hi = np.array([100 * c["ci95"][1] if c else np.nan for c in cells])
        ax.bar(x, rate, width * 0.9, color=colours[i % len(colours)], alpha=0.85,
               label=display_name(planner), yerr=[rate - lo, hi - rate], capsize=3,
               error_kw={"elinewidth": 1, "ecolor": "black"})
        for xi, c, h in zip(x, cells, hi, strict=True):
            if c:
                ax.text(xi, h + 1.5, f"{c['successes']}/{c['episodes']}", ha="center",
                        va="bottom", fontsize=7)
        for g, xi in zip(groups, x, strict=True):
            ref = (reference or {}).get(planner, {}).get(g)
            if ref is not None:
                ax.plot([xi - width * 0.45, xi + width * 0.45], [100 * ref] * 2, color="black",
                        lw=2.0, label=ref_label)
                ref_label = None
    ax.set_xticks(np.arange(len(groups)), names)
    ax.set_ylim(0, 112)
    ax.set_ylabel("success rate (%)")
    ax.set_title("Episodes that reached the goal without collision "
                 "(bars: 95 % Wilson interval)", fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    fig.legend(loc="outside right upper", fontsize=9, frameon=False)
    return fig


# --------------------------------------------------------------------------- the report

def write_report(store: ResultStore, eid: str, out: Path) -> list[Path]:
    """Write the full report of experiment ``eid`` of ``store`` into the folder ``out``
    (created if needed); returns the paths written, in this order:

    - ``report.md``: the markdown report (success table, failure reasons, path ratios,
      paired comparison), headed by what was run, on which machine, and the figures;
    - ``summary.json``: the summary, headed by the experiment id and the DB path (the
      document ``sonarnav montecarlo --json`` prints);
    - ``episodes.csv``: one row per episode;
    - ``params.yaml``: the experiment's parameters;
    - ``paths.png`` (``paths_figure``) and ``success.png`` (``success_figure``, with the
      thesis's Table 5.1 where the courses match).

    Worlds whose map file cannot be loaded any more are drawn as paths alone.
    """
    out.mkdir(parents=True, exist_ok=True)
    rows = store.episodes(eid)
    summary = summarize(rows)
    meta = next(e for e in store.experiments() if e["experiment_id"] == eid)
    params = out / "params.yaml"
    params.write_text(yaml.safe_dump(json.loads(meta["params"]), sort_keys=False))
    worlds: dict[str, World | None] = {}
    for row in rows:
        if row["world"] not in worlds:
            try:
                worlds[row["world"]] = load_world(row["world_source"])
            except (ValueError, OSError):
                worlds[row["world"]] = None  # map moved: draw the paths alone
    figures = [save_figure(paths_figure(worlds, rows, store.paths(eid)), out / "paths.png"),
               save_figure(success_figure(summary, reference=thesis_reference(summary)),
                           out / "success.png")]
    report = out / "report.md"
    report.write_text(markdown_report(summary, rows, intro=_intro(meta, rows, params),
                                      figures=[f.name for f in figures]), encoding="utf-8")
    summary_path = out / "summary.json"
    summary_path.write_text(json.dumps({"experiment_id": eid, "db": str(store.path)} | summary,
                                       indent=1) + "\n")
    csv_path = store.export_csv(out / "episodes.csv", eid)
    return [report, summary_path, csv_path, params, *figures]


def _intro(meta: dict, rows: list[dict], params: Path) -> str:
    """The report's first paragraph: what was run, how long it took and where."""
    wall = sum(r["wall_s"] or 0.0 for r in rows)
    return (f"Experiment `{meta['experiment_id']}` ({meta['description']}; "
            f"sonarnav {meta['version']}): seed {meta['seed']}, "
            f"{meta['n_tasks']} tasks × {1 + max(r['run'] for r in rows)} run(s) × "
            f"planners {', '.join(sorted({r['planner'] for r in rows}))}; "
            f"{len(rows)} episodes, "
            f"{wall / 60:.1f} min of episode compute time on {_machine()}. Parameters: "
            f"`{params.name}`.")


def _machine() -> str:
    return (f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}")
