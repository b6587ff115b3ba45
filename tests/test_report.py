"""Report: Wilson intervals by hand, the JSON summary, markdown tables and figures."""

import json
import math
import statistics

import pytest

from sonarnav.evaluation.summary import display_name, markdown_report, summarize, wilson_interval


def test_wilson_interval_24_of_25_by_hand():
    # p = 0.96, z² = 3.841459, z²/n = 0.153658, denominator 1.153658
    # centre = (0.96 + 0.076829) / 1.153658 = 0.898731
    # half = 1.959964 / 1.153658 * sqrt(0.96·0.04/25 + 3.841459/2500) = 0.094172
    lo, hi = wilson_interval(24, 25)
    assert lo == pytest.approx(0.898731 - 0.094172, abs=2e-6)
    assert hi == pytest.approx(0.898731 + 0.094172, abs=2e-6)


def test_wilson_interval_edges():
    # k = 0: lower bound 0, upper bound z²/(n + z²)
    z2 = 1.959963984540054 ** 2
    assert wilson_interval(0, 10) == pytest.approx((0.0, z2 / (10 + z2)))
    assert wilson_interval(25, 25) == pytest.approx((25 / (25 + z2), 1.0))
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(50, 100)
    assert 0.5 - lo == pytest.approx(hi - 0.5)  # symmetric at p = 1/2
    with pytest.raises(ValueError, match="successes <= n"):
        wilson_interval(3, 2)


def _rows():
    """vfh and vfh-star on two worlds, 5 paired tasks each (run 0)."""
    rows = []
    outcomes = {"vfh": ["reached", "collision", "trapped", "reached", "timeout"],
                "vfh-star": ["reached"] * 5}
    for planner, seq in outcomes.items():
        for world in ("course-a", "course-b"):
            for i, outcome in enumerate(seq):
                rows.append({"planner": planner, "world": world, "world_source": world,
                             "task_id": f"{world}#{i}", "run": 0, "outcome": outcome,
                             "time_s": 20.0, "path_length_m": 12.0 if planner == "vfh" else 15.0,
                             "shortest_path_m": 10.0, "seed": i, "start_x": 1.0,
                             "start_y": 2.0, "start_yaw": math.pi / 2, "goal_x": 8.0,
                             "goal_y": 9.0, "message": None, "params": None})
    rows[-1] = rows[-1] | {"outcome": "error", "message": "RuntimeError: boom"}
    return rows


def test_summary_counts_rates_intervals_and_pairs():
    summary = summarize(_rows())
    vfh, star = summary["planners"]["vfh"], summary["planners"]["vfh-star"]
    assert (vfh["episodes"], vfh["successes"], vfh["success_rate"]) == (10, 4, 0.4)
    assert (vfh["collisions"], vfh["timeouts"], vfh["trapped"], vfh["errors"]) == (2, 2, 2, 0)
    assert vfh["ci95"] == pytest.approx(wilson_interval(4, 10), abs=1e-4)
    assert vfh["path_ratio_median"] == 1.2
    assert star["per_world"]["course-b"]["successes"] == 4
    assert star["per_world"]["course-b"]["errors"] == 1
    assert set(star["per_world"]["course-a"]) == set(star) - {"per_world"}
    (pair,) = summary["paired"]
    # tasks 1, 2, 4 of course-a and 1, 2 of course-b: only vfh-star; course-b 4: neither
    assert (pair["a"], pair["b"]) == ("vfh", "vfh-star")
    assert (pair["both"], pair["only_a"], pair["only_b"], pair["neither"]) == (4, 0, 5, 1)
    assert pair["p_value"] == pytest.approx(2 / 2 ** 5)  # exact McNemar: 2 · P(X = 0 | 5, ½)
    json.dumps(summary)  # JSON-serialisable


def test_markdown_has_table_51_rows_thesis_columns_and_replays():
    rows = _rows()
    text = markdown_report(summarize(rows), rows)
    assert "| Course | VFH | VFH* | VFH (thesis) | VFH* (thesis) |" in text
    assert "| course-a | 2/5 · 40 % [" in text
    assert "| **All** | 4/10 · 40 % [17–69 %] | 9/10 · 90 % [60–98 %] | 28/50" in text
    assert "**error** RuntimeError: boom" in text
    assert ("sonarnav fly --world course-a --planner vfh --start 1.0 2.0 90 --goal 8.0 9.0 --seed 1"
            in text)
    assert display_name("vfh-plus") == "VFH+"


def test_figures_draw_one_panel_per_planner_and_course(tmp_path):
    from sonarnav.plotting import save_figure
    from sonarnav.plotting.report import paths_figure, success_figure

    rows = _rows()
    paths = {("vfh", "course-a#0", 0): [[1.0, 2.0], [4.0, 5.0], [8.0, 9.0]]}
    fig = paths_figure({"course-a": None, "course-b": None}, rows, paths)
    assert len(fig.axes) == 4
    assert fig.axes[0].get_title() == "VFH · course-a: 2/5 reached"
    assert save_figure(fig, tmp_path / "p.png").stat().st_size > 0
    fig = success_figure(summarize(rows), reference={"vfh": {"all": 0.5}})
    (ax,) = fig.axes
    assert [t.get_text() for t in ax.get_xticklabels()] == ["course-a", "course-b",
                                                             "all courses"]
    assert len(ax.patches) == 6  # 3 groups x 2 planners
    assert save_figure(fig, tmp_path / "s.png").stat().st_size > 0


def test_replay_commands_name_the_nearest_preset():
    import json as _json

    from sonarnav.config import preset
    from sonarnav.evaluation.summary import _overrides

    literal = preset("thesis-literal")
    assert _overrides(_json.dumps(literal.to_dict())) == " --preset thesis-literal"
    tuned = literal.with_overrides(["planner.mu1=6"])
    assert _overrides(_json.dumps(tuned.to_dict())) == \
        " --preset thesis-literal --set planner.mu1=6.0"
    assert _overrides(_json.dumps(preset("default").to_dict())) == ""


def test_the_pose_error_is_summarised_and_shown_only_when_estimated():
    rows = _rows()
    known = summarize(rows)
    assert known["planners"]["vfh"]["ate_rmse_m_mean"] is None     # rows before v2
    assert "Pose error" not in markdown_report(known, rows)
    for i, row in enumerate(rows):
        row["ate_rmse_m"] = 0.1 * (i % 4)                          # 0, 0.1, 0.2, 0.3, …
        row["pose_error_final_m"] = 0.5
    estimated = summarize(rows)
    vfh = [0.1 * (i % 4) for i, r in enumerate(rows) if r["planner"] == "vfh"]
    stats = estimated["planners"]["vfh"]
    assert stats["ate_rmse_m_mean"] == pytest.approx(sum(vfh) / len(vfh), abs=1e-4)
    assert stats["ate_rmse_m_median"] == pytest.approx(statistics.median(vfh), abs=1e-4)
    assert stats["pose_error_final_m_median"] == 0.5
    assert "## Pose error of the on-board estimate (m)" in markdown_report(estimated, rows)
