"""Monte Carlo reports: Table 5.1-style success tables with 95 % Wilson intervals, failure
reasons, path length relative to the shortest path, paired comparisons; JSON and markdown.

``summarize(rows)`` turns episode rows (``ResultStore.episodes``) into the JSON summary::

    {"planners": {NAME: {"episodes", "successes", "success_rate", "ci95": [lo, hi],
                         "collisions", "timeouts", "trapped", "errors",
                         "path_ratio_median", "ate_rmse_m_mean", "ate_rmse_m_median",
                         "pose_error_final_m_median", "recoveries",
                         "episodes_with_recoveries", "time_limit_successes",
                         "time_limit_episodes", "trapped_then", "failure_kinds",
                         "per_world": {WORLD: {same keys}}}},
     "paired": [{"a", "b", "both", "only_a", "only_b", "neither", "p_value"}]}

Success = reaching the goal with no collision (thesis §5.3). ``path_ratio`` is the flown
path length over the shortest collision-free path on the truth map (``tasks.FreeSpace``),
over successful episodes only. The pose error (``ate_rmse_m``: RMS over a flight of the
on-board estimate's distance from the true position; ``pose_error_final_m`` at the end)
is over every episode; 0 on the known pose (``localization.method = truth``).
``recoveries``: the recovery behaviours begun over all episodes (``planning.recovery``;
None if the rows predate them), ``episodes_with_recoveries`` the episodes with one.
``time_limit_successes`` of ``time_limit_episodes``: reached with the time limit as the
only end (the BARN protocol: ``experiment._time_limit_only``), and ``trapped_then`` the
outcomes without the no-progress rule of the episodes it ended (``{"reached": n, …}``);
None if the rows predate them. ``failure_kinds``: the failures by kind
(``evaluation.failures``, ``{"stall": n, …}``; None if the rows predate it).
"""

from __future__ import annotations

import json
import math
import re
import shlex
from collections import Counter, defaultdict
from collections.abc import Sequence
from itertools import combinations

import numpy as np
from scipy.stats import binomtest

from sonarnav.config import PRESETS

Z95 = 1.959963984540054  # two-sided 95 % standard normal quantile

# Thesis Table 5.1: successes out of 25 random start/goal pairs per course.
THESIS_TABLE_5_1 = {
    "vfh": {"course-a": 14, "course-b": 14, "course-c": 16, "course-d": 6},
    "vfh-star": {"course-a": 24, "course-b": 24, "course-c": 24, "course-d": 25},
}
THESIS_RUNS = 25


def thesis_reference(summary: dict) -> dict[str, dict[str, float]]:
    """The thesis's Table 5.1 success rates for the planners and courses of ``summary``:
    ``{planner: {course: rate, "all": rate over those courses}}``; empty unless every
    course of the summary is one of course-a … course-d."""
    worlds = world_order({w for p in summary["planners"].values() for w in p["per_world"]})
    out = {}
    for planner in summary["planners"]:
        table = THESIS_TABLE_5_1.get(planner, {})
        if worlds and set(worlds) <= set(table):
            out[planner] = {w: table[w] / THESIS_RUNS for w in worlds} | {
                "all": sum(table[w] for w in worlds) / (THESIS_RUNS * len(worlds))}
    return out


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (Wilson 1927).

    ``center = (p + z²/2n) / (1 + z²/n)``, ``half = z/(1 + z²/n) · sqrt(p(1−p)/n + z²/4n²)``
    with ``p = successes / n``. Returns ``(lo, hi)`` in [0, 1]; ``(0, 1)`` when n = 0.
    """
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1.0 + z * z / n
    center = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (max(0.0, center - half), min(1.0, center + half))


def world_order(names) -> list[str]:
    """World names in natural order (``world_2`` before ``world_10``)."""
    return sorted(names, key=lambda n: [int(t) if t.isdigit() else t
                                        for t in re.split(r"(\d+)", n)])


def display_name(planner: str) -> str:
    """``vfh-star`` → ``VFH*``, ``vfh-plus`` → ``VFH+``, ``vfh`` → ``VFH``."""
    return planner.upper().replace("-PLUS", "+").replace("-STAR", "*")


def _stats(rows: list[dict]) -> dict:
    n = len(rows)
    k = sum(1 for r in rows if r["outcome"] == "reached")
    lo, hi = wilson_interval(k, n)
    ratios = [r["path_length_m"] / r["shortest_path_m"] for r in rows
              if r["outcome"] == "reached" and r.get("shortest_path_m")]
    outcomes = [r["outcome"] for r in rows]
    ates = [r["ate_rmse_m"] for r in rows if r.get("ate_rmse_m") is not None]
    finals = [r["pose_error_final_m"] for r in rows
              if r.get("pose_error_final_m") is not None]
    recoveries = [r["recoveries"] for r in rows if r.get("recoveries") is not None]
    # the time limit as the only end (the BARN protocol): None if the rows predate it
    endings = [(r["outcome"], r["time_limit_outcome"]) for r in rows
               if r.get("time_limit_outcome") is not None]
    late = Counter(ending for outcome, ending in endings if outcome == "trapped")
    kinds = Counter(r["failure"] for r in rows if r.get("failure") is not None)
    judged = all(r["outcome"] == "reached" or r.get("failure") is not None for r in rows)
    return {
        "episodes": n, "successes": k, "success_rate": k / n if n else 0.0,
        "ci95": [round(lo, 4), round(hi, 4)],
        "collisions": outcomes.count("collision"), "timeouts": outcomes.count("timeout"),
        "trapped": outcomes.count("trapped"), "failsafes": outcomes.count("failsafe"),
        "errors": outcomes.count("error"),
        "path_ratio_median": round(float(np.median(ratios)), 3) if ratios else None,
        # the on-board estimate against the truth (m; 0 on the known pose, None if the
        # rows predate it)
        "ate_rmse_m_mean": round(float(np.mean(ates)), 4) if ates else None,
        "ate_rmse_m_median": round(float(np.median(ates)), 4) if ates else None,
        "pose_error_final_m_median": round(float(np.median(finals)), 4) if finals else None,
        "recoveries": sum(recoveries) if recoveries else None,
        "episodes_with_recoveries": sum(1 for c in recoveries if c) if recoveries else None,
        "time_limit_successes": (sum(1 for _, e in endings if e == "reached")
                                 if endings else None),
        "time_limit_episodes": len(endings) if endings else None,
        # the episodes the no-progress rule ended, by their outcome without it: a slow
        # honest detour (reached), a stall (the time limit), or a later collision
        "trapped_then": dict(sorted(late.items())) if endings else None,
        # why the failures failed (evaluation.failures), None if the rows predate it
        "failure_kinds": dict(sorted(kinds.items())) if judged else None,
    }


def _paired(rows: list[dict], planners: list[str]) -> list[dict]:
    """Episode-by-episode comparison of each pair of planners on the same (task, run),
    with the exact McNemar p-value (two-sided binomial test on the discordant pairs)."""
    reached = {(r["planner"], r["task_id"], r["run"]): r["outcome"] == "reached" for r in rows}
    out = []
    for a, b in combinations(planners, 2):
        keys = sorted({(t, n) for p, t, n in reached if p == a}
                      & {(t, n) for p, t, n in reached if p == b})
        pairs = [(reached[(a, *key)], reached[(b, *key)]) for key in keys]
        only_a = sum(1 for x, y in pairs if x and not y)
        only_b = sum(1 for x, y in pairs if y and not x)
        discordant = only_a + only_b
        out.append({
            "a": a, "b": b, "both": sum(1 for x, y in pairs if x and y),
            "only_a": only_a, "only_b": only_b,
            "neither": sum(1 for x, y in pairs if not (x or y)),
            "p_value": (float(f"{binomtest(only_a, discordant).pvalue:.3g}")
                        if discordant else 1.0),
        })
    return out


def summarize(rows: list[dict]) -> dict:
    """The JSON summary (module docstring) of episode rows; planners and worlds sorted."""
    by_planner: dict[str, list[dict]] = defaultdict(list)
    for row in rows:
        by_planner[row["planner"]].append(row)
    planners: dict[str, dict] = {}
    for name in sorted(by_planner):
        mine = by_planner[name]
        worlds: dict[str, list[dict]] = defaultdict(list)
        for row in mine:
            worlds[row["world"]].append(row)
        planners[name] = _stats(mine) | {"per_world": {w: _stats(worlds[w])
                                                        for w in world_order(worlds)}}
    return {"planners": planners, "paired": _paired(rows, sorted(by_planner))}


# --------------------------------------------------------------------------- markdown

def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def _cell(stats: dict) -> str:
    lo, hi = stats["ci95"]
    return (f"{stats['successes']}/{stats['episodes']} · {_pct(stats['success_rate'])} "
            f"[{100 * lo:.0f}–{100 * hi:.0f} %]")


def _table(header: list[str], body: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in body]


def _thesis_cell(planner: str, world: str | None, worlds: list[str]) -> str:
    table = THESIS_TABLE_5_1[planner]
    chosen = worlds if world is None else [world]
    k, n = sum(table[w] for w in chosen), THESIS_RUNS * len(chosen)
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} · {_pct(k / n)} [{100 * lo:.0f}–{100 * hi:.0f} %]"


def success_table(summary: dict) -> list[str]:
    """Markdown lines of the Table 5.1-style success table: one row per course and one
    overall, one column per planner, plus the thesis's numbers when the courses match."""
    return preset_table({"": summary})


def preset_table(summaries: dict[str, dict]) -> list[str]:
    """``success_table`` for several summaries side by side (e.g. one per parameter
    preset): a column per (summary, planner), headed "planner · name" when the name is
    not empty, then the thesis's numbers for the planners it reports."""
    columns = [(name, p) for name, summary in summaries.items() for p in summary["planners"]]
    worlds = world_order({w for summary in summaries.values()
                          for p in summary["planners"].values() for w in p["per_world"]})
    planners = list(dict.fromkeys(p for _, p in columns))
    thesis = [p for p in planners if p in THESIS_TABLE_5_1
              and set(worlds) <= set(THESIS_TABLE_5_1[p])]
    header = ["Course"] + [display_name(p) + (f" · {name}" if name else "")
                           for name, p in columns] + \
        [f"{display_name(p)} (thesis)" for p in thesis]
    body = []
    for world in [*worlds, None]:
        cells = []
        for name, p in columns:
            stats = summaries[name]["planners"][p]
            stats = stats if world is None else stats["per_world"].get(world)
            cells.append(_cell(stats) if stats else "–")
        body.append([world or "**All**", *cells, *(_thesis_cell(p, world, worlds) for p in thesis)])
    return _table(header, body)


def markdown_report(summary: dict, rows: list[dict], *, title: str = "Monte Carlo results",
                    intro: str = "", figures: Sequence[str] = (), max_failures: int = 15,
                    max_world_rows: int = 12) -> str:
    """The report as markdown: success table (per course and overall, Wilson 95 %
    intervals; the thesis's Table 5.1 beside it when the courses match), failure reasons
    and path length ratios (per course for up to ``max_world_rows`` courses), the paired
    comparison, and the failed episodes (at most ``max_failures`` per planner) with the
    ``sonarnav fly`` command that replays each (``--set`` for non-default parameters)."""
    planners = list(summary["planners"])
    worlds = world_order({w for p in summary["planners"].values() for w in p["per_world"]})
    lines = [f"# {title}", ""] + ([intro, ""] if intro else [])
    lines += ["## Success rate (reached the goal without collision)", "",
              "successes/episodes · rate [95 % Wilson interval]", "", *success_table(summary)]

    shown = [*worlds, None] if len(worlds) <= max_world_rows else [None]
    header = ["Course"] + [display_name(p) for p in planners]
    lines += ["", "## Failure reasons", ""]
    body = [[world or "**All**"] + [_reasons(summary, p, world) for p in planners]
            for world in shown]
    lines += _table(header, body)

    lines += ["", "## Path length / shortest path (successful episodes, median)", "",
              "The shortest path is the shortest collision-free path for the vehicle disc on "
              "the truth map, to the goal circle (16-connected grid, ≤ 3 % long).", ""]
    body = [[world or "**All**"] + [_ratio(summary, p, world) for p in planners]
            for world in shown]
    lines += _table(header, body)

    for key, title, intro, cell in (
            ("ate_rmse_m_mean", "Pose error of the on-board estimate (m)",
             "ATE (RMS of true minus estimated position over a flight): mean · median; "
             "the error at the end: median.", _pose_error),
            ("recoveries", "Recoveries from a stall",
             "Recovery behaviours begun (back up, turn, mark the place tried: "
             "`planning.recovery`) in all, and the episodes with one.", _recoveries),
            ("time_limit_episodes", "With the time limit as the only end (BARN protocol)",
             "The same episodes flown without the no-progress rule (`sim.trapped_time_s` "
             "without `sim.progress_m` of progress): reached, and what became of the "
             "episodes the rule ended — reached later (a slow detour), the time limit (a "
             "stall), a collision.",
             _time_limit_only),
            ("failure_kinds", "Failure kinds (from the vehicle's own final map)",
             "`door` and `thin gap`: no way to the goal left on its own map, the way the "
             "truth has closed between larger obstacles or only thin ones; `exploration`: the "
             "only way leads through cells no beam declared free; `stall`: a way through "
             "declared-free cells was open (`evaluation.failures`).", _failure_kinds)):
        if any(p.get(key) for p in summary["planners"].values()):
            lines += ["", f"## {title}", "", intro, ""]
            body = [[world or "**All**"] + [cell(summary, p, world) for p in planners]
                    for world in shown]
            lines += _table(header, body)

    if summary["paired"]:
        lines += ["", "## Paired comparison (same task, same sensor-noise seed)", ""]
        body = [[f"{display_name(c['a'])} vs {display_name(c['b'])}", str(c["both"]),
                 str(c["only_a"]), str(c["only_b"]), str(c["neither"]),
                 f"{c['p_value']:.3g}"] for c in summary["paired"]]
        lines += _table(["Pair (a vs b)", "both reached", "only a", "only b", "neither",
                         "McNemar exact p"], body)

    lines += _failures(rows, max_failures)
    if figures:
        lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    return "\n".join(lines) + "\n"


def _stats_of(summary: dict, planner: str, world: str | None) -> dict | None:
    stats: dict = summary["planners"][planner]
    return stats if world is None else stats["per_world"].get(world)


def _ratio(summary: dict, planner: str, world: str | None) -> str:
    stats = _stats_of(summary, planner, world)
    value = stats and stats["path_ratio_median"]
    return f"{value:.2f}" if value else "–"


def _pose_error(summary: dict, planner: str, world: str | None) -> str:
    stats = _stats_of(summary, planner, world)
    if stats is None or stats.get("ate_rmse_m_mean") is None:
        return "—"
    return (f"{stats['ate_rmse_m_mean']:.3f} · {stats['ate_rmse_m_median']:.3f}; "
            f"{stats['pose_error_final_m_median']:.3f}")


def _recoveries(summary: dict, planner: str, world: str | None) -> str:
    stats = _stats_of(summary, planner, world)
    if stats is None or stats.get("recoveries") is None:
        return "—"
    return f"{stats['recoveries']} in {stats['episodes_with_recoveries']} episodes"


def _time_limit_only(summary: dict, planner: str, world: str | None) -> str:
    stats = _stats_of(summary, planner, world)
    if stats is None or stats.get("time_limit_episodes") is None:
        return "—"
    k, n = stats["time_limit_successes"], stats["time_limit_episodes"]
    later = stats["trapped_then"]
    words = {"reached": "reached later", "timeout": "stalled", "collision": "collided"}
    parts = [f"{count} {words.get(ending, ending)}" for ending, count in later.items()]
    return f"{k}/{n} · {_pct(k / n)}" + (f"; trapped: {', '.join(parts)}" if parts else "")


def _failure_kinds(summary: dict, planner: str, world: str | None) -> str:
    stats = _stats_of(summary, planner, world)
    if stats is None or stats.get("failure_kinds") is None:
        return "—"
    return " · ".join(f"{n} {kind}" for kind, n in stats["failure_kinds"].items()) or "none"


def _reasons(summary: dict, planner: str, world: str | None) -> str:
    stats = _stats_of(summary, planner, world)
    if stats is None:
        return "–"
    parts = [f"{stats[key]} {label}" for key, label in (
        ("collisions", "collision"), ("timeouts", "timeout"), ("trapped", "trapped"),
        ("failsafes", "failsafe"), ("errors", "error")) if stats.get(key)]
    return " · ".join(parts) or "none"


def _overrides(params_json: str | None) -> str:
    """`` --preset NAME --set group.key=value …``: the preset nearest to the parameters
    (fewest differences; ``default`` is left out of the command) and every parameter
    that differs from it."""
    if not params_json:
        return ""
    params = json.loads(params_json)

    def changes(base: dict) -> list[str]:
        return [f"{g}.{k}={v}" for g, group in params.items() for k, v in group.items()
                if base.get(g, {}).get(k) != v]

    name, changed = min(((n, changes(c.to_dict())) for n, c in PRESETS.items()),
                        key=lambda item: len(item[1]))
    command = "" if name == "default" else f" --preset {name}"
    return command + (" --set " + " ".join(changed) if changed else "")


def _failures(rows: list[dict], limit: int) -> list[str]:
    """Failed episodes, at most ``limit`` per planner, each with its replay command."""
    failed = [r for r in rows if r["outcome"] != "reached"]
    if not failed:
        return []
    lines = ["", f"## Failed episodes ({len(failed)})", "",
             "Each line replays with `sonarnav fly` (same world, start, goal, noise seed).", ""]
    shown = []
    for planner in sorted({r["planner"] for r in failed}):
        shown += [r for r in failed if r["planner"] == planner][:limit]
    for r in shown:
        config = _overrides(r.get("params"))
        what = r["message"] if r["outcome"] == "error" else f"after {r['time_s']:.1f} s"
        lines.append(
            f"* {display_name(r['planner'])} · {r['world']} · {r['task_id']} run {r['run']}: "
            f"**{r['outcome']}** {what} — `sonarnav fly --world {shlex.quote(r['world_source'])} "
            f"--planner {r['planner']} --start {r['start_x']!r} {r['start_y']!r} "
            f"{math.degrees(r['start_yaw']):.12g} --goal {r['goal_x']!r} {r['goal_y']!r} "
            f"--seed {r['seed']}{config}`")
    if len(failed) > len(shown):
        lines.append(f"* … and {len(failed) - len(shown)} more (see the CSV export)")
    return lines
