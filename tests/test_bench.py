"""``sonarnav bench``: the report's keys and types on a tiny plan (timings are never
asserted: they depend on the machine)."""

import json
import math

import pytest

from sonarnav.cli import main
from sonarnav.evaluation.bench import BenchPlan, format_report, run_benchmarks
from sonarnav.evaluation.bench_corpus import percentiles, posts_world, square_world
from sonarnav.planning import planner_names

STATS = {"mean", "median", "p95", "p99"}


@pytest.fixture(scope="module")
def report():
    return run_benchmarks(plan=BenchPlan.tiny())


def _is_stats(value) -> bool:
    return (isinstance(value, dict) and set(value) == STATS
            and all(isinstance(v, float) and math.isfinite(v) and v >= 0
                    for v in value.values()))


def test_report_has_every_key_with_its_type(report):
    assert set(report["machine"]) >= {"cpu", "cores", "python", "numpy"}
    assert isinstance(report["machine"]["cores"], int)
    assert set(report["decision_ms"]) == set(planner_names())
    assert all(_is_stats(v) for v in report["decision_ms"].values())
    assert _is_stats(report["decision_forced_search_ms"]["vfh-star"])
    assert list(report["vfh_star_depth_ms"]) == [str(n) for n in range(1, 8)]
    assert all(_is_stats(v) for v in report["vfh_star_depth_ms"].values())
    for key in ("sonar_us", "certainty_update_us", "collision_check_us"):
        assert _is_stats(report[key]), key
    assert set(report["episode_sim_s_per_s"]) == set(planner_names())
    assert all(isinstance(v, float) and v > 0 for v in report["episode_sim_s_per_s"].values())
    assert set(report["montecarlo_episodes_per_s"]) == {"1", "2"}
    assert all(v > 0 for v in report["montecarlo_episodes_per_s"].values())
    assert isinstance(report["cold_start_s"], float) and report["cold_start_s"] > 0
    assert isinstance(report["cold_start_compiled_s"], float)
    assert report["cold_start_compiled_s"] > 0
    assert set(report["world_prep"]) == {"size_m", "tasks", "seconds", "peak_gb"}
    assert report["world_prep"]["seconds"] > 0 and report["world_prep"]["peak_gb"] > 0
    sizes = report["world_size"]
    assert set(sizes) == {"size_m", "cell_m"}
    for row in (*sizes["size_m"].values(), *sizes["cell_m"].values()):
        assert set(row) == {"decision_ms", "sim_s_per_s", "grid_cells"}
    assert list(report["route"]) == ["course-a"]
    for row in report["route"].values():
        assert row["plans"] >= 1 and row["grid_cells"] > 0 and row["sim_s_per_s"] > 0
        for key in ("incremental_ms", "full_ms", "decision_ms"):
            assert _is_stats(row[key]), key
    ratios = report["ratios"]
    assert set(ratios["route_full_over_incremental_mean"]) == {"course-a"}
    assert ratios["vfh_star_global_over_vfh_star_decision_mean"] > 0
    assert report["corpus"]["flights"] == ["course-a", "course-b", "course-c", "course-d",
                                           "bench-posts"]
    json.dumps(report)  # JSON-friendly


def test_text_report_names_every_planner(report):
    text = format_report(report)
    for name in planner_names():
        assert f"decision {name} " in text
    assert "n_g=7" in text and "cold start" in text
    assert "plan, incremental" in text and "plan, full (plan_route)" in text


def test_cli_quick_json_prints_and_writes_the_report(capsys, tmp_path, monkeypatch, report):
    plans = []

    def fake(config, *, plan, progress):
        plans.append(plan)
        progress("corpus")
        return report

    monkeypatch.setattr("sonarnav.cli.bench.run_benchmarks", fake)
    out = tmp_path / "sub" / "r.json"
    assert main(["bench", "--quick", "--json", "--out", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads(out.read_text()) == json.loads(json.dumps(report))
    assert main(["bench"]) == 0
    assert "decision vfh-star" in capsys.readouterr().out
    assert plans == [BenchPlan.quick(), BenchPlan()]


def test_percentiles_and_worlds():
    assert percentiles([1.0, 2.0, 3.0], 1e3)["median"] == 2000.0
    assert percentiles([1.0, 2.0, 6.0])["mean"] == 3.0
    assert all(math.isnan(v) for v in percentiles([]).values())
    posts = posts_world()
    assert posts.occupied.any() and posts.start is not None and posts.goal is not None
    assert square_world(10.0).size_m == (10.0, 10.0)
