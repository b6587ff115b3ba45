"""MkDocs hooks: the pages that are generated at build time, so that they cannot drift.

* ``<!-- generated: config -->`` (configuration.md): every parameter group with each
  key's default, unit, accepted range and meaning, from the code ``sonarnav config show``
  runs, and the file it prints;
* ``<!-- generated: bench -->`` (performance.md): the tables of
  ``benchmarks/results.json``, the output of ``sonarnav bench``.

Listed under ``hooks:`` in mkdocs.yml; excluded from the site by ``exclude_docs``.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
from pathlib import Path
from typing import Any

CONFIG_MARK = "<!-- generated: config -->"
BENCH_MARK = "<!-- generated: bench -->"
RESULTS = Path("benchmarks") / "results.json"     # relative to mkdocs.yml


def sonarnav_config_api() -> tuple[Any, dict[str, Any], dict[str, type], Any]:
    """The one place that imports what ``sonarnav config show`` is made of:
    ``(format_config, PRESETS, groups(), describe)``, every group with the ones the
    planners register. If these names move, change only this function."""
    from sonarnav.cli.common import format_config
    from sonarnav.config import PRESETS, describe, groups
    return format_config, PRESETS, groups(), describe


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    if CONFIG_MARK in markdown:
        markdown = markdown.replace(CONFIG_MARK, config_markdown())
    if BENCH_MARK in markdown:
        root = Path(config["config_file_path"]).parent
        markdown = markdown.replace(BENCH_MARK, bench_markdown(root / RESULTS))
    return markdown


# ---------------------------------------------------------------- configuration


def config_markdown() -> str:
    """One table per group (key, default, the other presets where they differ, unit,
    range, meaning), then the YAML that ``sonarnav config show`` prints."""
    import yaml

    format_config, presets, groups, describe = sonarnav_config_api()
    shown = {name: yaml.safe_load(format_config(cfg, "yaml")) for name, cfg in presets.items()}
    default_name = "default" if "default" in shown else next(iter(shown))
    others = [name for name in shown if name != default_name]
    out = []
    for group, cls in groups.items():
        fields = {f.name: f for f in dataclasses.fields(cls)}
        about = (cls.__doc__ or "").strip().split("\n\n")[0]
        out.append(f"## `{group}`\n\n{' '.join(about.split())}\n")
        head = ["key", default_name, *others, "unit", "range", "meaning"]
        rows = []
        for key, value in shown[default_name][group].items():
            info = describe(fields[key])
            cells = [f"<code>{_e(group)}.{_e(key)}</code>", _code(value)]
            for name in others:
                other = shown[name][group][key]
                cells.append(_code(other) if other != value else "")
            cells += [_e(info["unit"]), _e(info["range"]), _e(info["meaning"])]
            rows.append(cells)
        out.append(_html_table(head, rows, ids=[f"{group}.{key}" for key in shown[
            default_name][group]]))
    text = format_config(presets[default_name], "yaml")
    out.append(f"## The file `sonarnav config show` prints\n\n```yaml\n{text.rstrip()}\n```\n")
    return "\n".join(out)


def _code(value: Any) -> str:
    text = (str(value).lower() if isinstance(value, bool)
            else json.dumps(value) if isinstance(value, str) else repr(value))
    return f"<code>{_e(text)}</code>"


# ---------------------------------------------------------------- benchmarks


def bench_markdown(path: Path) -> str:
    """The tables of a ``sonarnav bench`` JSON report (keys: benchmarks/README.md)."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the performance page is generated from it "
                                "(`sonarnav bench --out benchmarks/results.json`)")
    data = json.loads(path.read_text(encoding="utf-8"))
    machine = data["machine"]
    out = [f"Measured on **{machine['cores']} cores of an {machine['cpu']}**, Python "
           f"{machine['python']}, NumPy {machine['numpy']} (the `machine` key of "
           f"`{RESULTS.as_posix()}`)."]
    corpus = data.get("corpus")
    if corpus:
        out.append(f"Corpus: {corpus['states']} decision states and {corpus['readings']} "
                   f"readings from {corpus['flight_s']:g} s flights on "
                   f"{', '.join(f'`{w}`' for w in corpus['flights'])}.")
    out.append(_section("One planner decision (ms)", "planner",
                        {f"`{k}`": v for k, v in data.get("decision_ms", {}).items()}
                        | {f"`{k}`, A\\* on every decision": v
                           for k, v in data.get("decision_forced_search_ms", {}).items()}))
    out.append(_section("One VFH\\* decision by look-ahead depth n_g (ms)", "n_g",
                        data.get("vfh_star_depth_ms", {})))
    kernels = {label: data[key] for key, label in (
        ("sonar_us", "nearest echo of one beam"),
        ("certainty_update_us", "certainty-grid update, one reading"),
        ("collision_check_us", "collision check, one physics tick")) if key in data}
    out.append(_section("Kernels (µs)", "kernel", kernels))
    out.append(_episodes(data))
    mc = data.get("montecarlo_episodes_per_s")
    if mc:
        out.append(_table("Monte Carlo throughput", ["workers", "episodes per wall second"],
                          [[k, _num(v)] for k, v in mc.items()]))
    start = [[label, _num(data[key])] for key, label in (
        ("cold_start_s", "first flight after an install (kernels compiled)"),
        ("cold_start_compiled_s", "first flight of a later process (kernels cached)"))
        if key in data]
    if start:
        out.append(_table("Cold start (s)", ["fresh `python -c` that flies 2 s", "s"], start))
    prep = data.get("world_prep")
    if prep:
        out.append(_table("A large world", ["world", "tasks", "wall s", "peak memory (GB)"],
                          [[f"{prep['size_m']:g} m × {prep['size_m']:g} m",
                            prep["tasks"], _num(prep["seconds"]), _num(prep["peak_gb"])]]))
    sizes = data.get("world_size", {})
    for key, title, label in (
            ("size_m", "World size: a VFH\\* flight in a square world", "side (m)"),
            ("cell_m", "Certainty cell size: a VFH\\* flight on course-a", "`grid.cell_m` (m)")):
        if key in sizes:
            out.append(_table(title,
                              [label, "decision median (ms)", "simulated s per wall s",
                               "certainty cells"],
                              [[k, _num(v["decision_ms"]), _num(v["sim_s_per_s"]),
                                f"{v['grid_cells']:,}"] for k, v in sizes[key].items()]))
    out.append(_route(data.get("route", {})))
    ratios = data.get("ratios")
    if ratios:
        rows = []
        if "vfh_star_speedup_vs_thesis_matlab" in ratios:
            rows.append(["VFH\\* median decision against the thesis's 0.15 s MATLAB "
                         "iteration", f"1/{ratios['vfh_star_speedup_vs_thesis_matlab']:.0f}"])
        if "vfh_star_p99_share_of_5hz_budget" in ratios:
            rows.append(["VFH\\* p99 decision as a share of the 0.2 s (5 Hz) budget",
                         f"{100 * ratios['vfh_star_p99_share_of_5hz_budget']:.2g} %"])
        out.append(_table("Against the thesis", ["ratio", "value"], rows))
    return "\n\n".join(part for part in out if part) + "\n"


def _section(title: str, name: str, stats: dict[str, dict[str, float]]) -> str:
    """A table of ``{median, p95, p99[, mean]}`` timings, one row per entry."""
    if not stats:
        return ""
    columns = [c for c in ("median", "p95", "p99", "mean")
               if any(c in s for s in stats.values())]
    rows = [[label, *(_num(s[c]) if c in s else "" for c in columns)]
            for label, s in stats.items()]
    return _table(title, [name, *columns], rows)


def _episodes(data: dict[str, Any]) -> str:
    speed = data.get("episode_sim_s_per_s", {})
    if not speed:
        return ""
    episodes = data.get("episodes", {})
    rows = []
    for planner, ratio in speed.items():
        e = episodes.get(planner, {})
        rows.append([f"`{planner}`", e.get("world", ""), e.get("outcome", ""),
                     _num(e["sim_s"]) if "sim_s" in e else "",
                     _num(e["wall_s"]) if "wall_s" in e else "", _num(ratio)])
    return _table("A whole episode", ["planner", "world", "outcome", "simulated s", "wall s",
                                      "simulated s per wall s"], rows)


def _route(route: dict[str, Any]) -> str:
    """The route layer of vfh-star-global: a plan repaired against the full replan."""
    if not route:
        return ""
    rows = []
    for world, r in route.items():
        inc, full, dec = r["incremental_ms"], r["full_ms"], r["decision_ms"]
        rows.append([f"`{world}`", f"{r['grid_cells']:,}", r["plans"], _num(inc["mean"]),
                     _num(inc["p99"]), _num(full["mean"]), _num(full["mean"] / inc["mean"]),
                     _num(dec["mean"]), _num(dec["p99"]), _num(r["sim_s_per_s"])])
    return _table("The route layer of `vfh-star-global` in flight",
                  ["world", "map cells", "plans", "plan mean (ms)", "plan p99 (ms)",
                   "full replan mean (ms)", "full / repaired", "decision mean (ms)",
                   "decision p99 (ms)", "simulated s per wall s"], rows)


def _table(title: str, head: list[str], rows: list[list[Any]]) -> str:
    lines = [f"### {title}", "", "| " + " | ".join(head) + " |",
             "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _num(value: float) -> str:
    """Three significant digits, never in exponent notation."""
    if isinstance(value, int) or not math.isfinite(value) or abs(value) >= 1000:
        return f"{value:,.0f}" if math.isfinite(value) else str(value)
    text = f"{value:.3g}"
    return f"{value:.0f}" if "e" in text else text


# ---------------------------------------------------------------- HTML


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _html_table(head: list[str], rows: list[list[str]], ids: list[str]) -> str:
    """An HTML table (cells already escaped): meanings hold ``|``, ``*`` and ``_``, which
    a Markdown table would read as syntax."""
    parts = ["<table>", "<thead><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head)
             + "</tr></thead>", "<tbody>"]
    parts += [f'<tr id="{_e(i)}">' + "".join(f"<td>{c}</td>" for c in row) + "</tr>"
              for i, row in zip(ids, rows, strict=True)]
    parts += ["</tbody>", "</table>", ""]
    return "\n".join(parts)
