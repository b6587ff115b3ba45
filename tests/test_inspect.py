"""Inspection figures drawn from recorded decisions (Agg backend, see conftest)."""

from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest

from helpers import observe
from sonarnav.config import Config
from sonarnav.geometry import GridGeometry, Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning import make_planner
from sonarnav.planning.histogram import thresholds
from sonarnav.plotting import inspect
from sonarnav.plotting.flight import draw_believed
from sonarnav.recording import DecisionRecord
from sonarnav.sim.recorders import Snapshot

RES, CENTRE = 0.15, 40
XY = (CENTRE + 0.5) * RES


def decision_for(name: str, *, wall: bool = True, left_cell: bool = False,
                 search: bool = True):
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, RES, 80, 80))
    if wall:
        grid.counts[CENTRE - 8:CENTRE + 9, CENTRE + 10] = 20     # 1.5 m ahead
    if left_cell:
        grid.counts[CENTRE + 6, CENTRE - 2] = 20                 # inside the left circle
    cfg = Config.from_dict({"planner": {"always_search": search}})
    planner = make_planner(name, cfg)
    return planner.decide(observe(grid, Pose(XY, XY, 0.0), (XY + 6.0, XY), speed=1.5)), grid


@pytest.mark.parametrize("name", ["vfh", "vfh-plus", "vfh-star"])
def test_inspection_figure_has_the_six_panels(name, tmp_path):
    decision, grid = decision_for(name)
    fig = inspect.inspection_figure(decision, counts=grid.counts, geometry=grid.geometry,
                                    grid_config=grid.config, planner_name=name)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert any("fig. 4.2" in t for t in titles) and any("fig. 4.3" in t for t in titles)
    assert any("fig. 4.4" in t for t in titles)
    assert any("fig. 4.7" in t or "VFH" in t for t in titles)
    assert any("look-ahead tree" in t for t in titles)
    plt.close(fig)
    path = inspect.save_inspection(decision, tmp_path / "sub" / f"{name}.png",
                                   planner_name=name, dpi=30)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_draw_functions_return_their_artists():
    decision, _ = decision_for("vfh-star", wall=False, left_cell=True)
    assert decision.searched and decision.record.histograms.limits[0] < 3.14
    fig = plt.figure()
    ax = fig.add_subplot(1, 2, 1)
    polar = fig.add_subplot(1, 2, 2, projection="polar")
    n_candidates = len(decision.record.candidates)
    rose = inspect.draw_sector_rose(polar, decision)
    assert len(rose) == 1 + n_candidates + 3           # bars, candidates, target, chosen, yaw
    density = inspect.draw_polar_density(ax, decision)
    assert len(density[0]) == 72                       # one bar per sector
    tau = thresholds(Config(), 0.2)
    assert [a.get_label() for a in density[1:3]] == [f"τ_low = {tau.low:g}",
                                                     f"τ_high = {tau.high:g}"]
    tree = inspect.draw_search_tree(ax, decision)
    assert len(tree) >= len(decision.record.search.tree) - 1
    circles = inspect.draw_turning_circles(ax, decision)
    labels = [a.get_label() for a in circles]
    assert "φ_l (left limit)" in labels and "φ_r (right limit)" not in labels
    plt.close(fig)


def test_tree_panel_without_a_search_says_so():
    decision, _ = decision_for("vfh-star", wall=False, search=False)
    fig, ax = plt.subplots()
    (text,) = inspect.draw_search_tree(ax, decision)
    assert "no look-ahead" in text.get_text()
    plt.close(fig)


def _trace(decision, grid, *, drift_m: float = 0.0):
    """A recorded flight of one decision: 11 ticks along x, the estimate ``drift_m``
    north of the truth."""
    t = np.linspace(0.0, 1.0, 11)
    x, y = XY - 1.0 + t, np.full(11, XY)
    return SimpleNamespace(decisions=[DecisionRecord(0.5, decision.record.pose, decision,
                                                     1e-3)],
                           snapshots=[Snapshot(0.0, grid.counts.copy())], t=t, x=x, y=y,
                           est_x=x.copy(), est_y=y + drift_m * t)


def test_inspection_on_an_estimated_pose_draws_the_believed_and_the_true_path(tmp_path):
    decision, grid = decision_for("vfh-star")
    fig, ax = plt.subplots()
    assert draw_believed(ax, _trace(decision, grid)) == []       # flown on the true pose
    est, true, here = draw_believed(ax, _trace(decision, grid, drift_m=0.3), until_s=0.5)
    assert [a.get_label() for a in (est, true, here)] == ["believed path", "true path",
                                                           "true position"]
    assert len(true.get_xdata()) == 6 and here.get_xdata()[0] == pytest.approx(XY - 0.5)
    assert est.get_ydata()[-1] == pytest.approx(XY + 0.15)
    plt.close(fig)
    for drift, drawn in ((0.0, False), (0.3, True)):
        fig = inspect.inspection_figure(decision, counts=grid.counts, geometry=grid.geometry,
                                        grid_config=grid.config,
                                        trace=_trace(decision, grid, drift_m=drift), t_s=0.5)
        labels = {line.get_label() for ax in fig.axes for line in ax.get_lines()}
        assert ("believed path" in labels) == drawn and ("true path" in labels) == drawn
        plt.close(fig)


def test_inspect_episode_checks_its_arguments(tmp_path):
    decision, grid = decision_for("vfh-plus")
    trace = _trace(decision, grid)
    episode = SimpleNamespace(trace=trace, grid=grid)
    with pytest.raises(ValueError, match=r"step must be in \[0, 0\]"):
        inspect.inspect_episode(episode, 3, tmp_path / "x.png")
    with pytest.raises(ValueError, match="record=True"):
        inspect.inspect_episode(SimpleNamespace(trace=None), 0, tmp_path / "x.png")
    out = inspect.inspect_episode(episode, 0, tmp_path / "x.png", planner_name="vfh-plus",
                                  dpi=30)
    assert out.read_bytes()[:4] == b"\x89PNG"
