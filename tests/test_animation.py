"""Flight animations: bounded frame counts, the map filling in, GIF and MP4 output, and
one-line errors for a bad file name or a missing extra."""

import sys

import numpy as np
import pytest
from PIL import Image

from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.cli import main
from sonarnav.plotting.animation import AnimationError, FlightAnimator


def _fly(tmp_path, name, seconds, **options):
    config = Config().with_overrides([f"sim.time_limit_s={seconds}"])
    world = load_world("fig3-1")
    animator = FlightAnimator(tmp_path / name, world, world.goal, config, progress=False,
                              **options)
    episode = run_episode(world, make_planner("vfh-star", config), config,
                          np.random.default_rng(0), recorders=[animator])
    return animator, episode


def test_gif_frames_are_bounded_and_show_the_map_filling_in(tmp_path):
    animator, episode = _fly(tmp_path, "f.gif", 8, fps=10, max_frames=12, dpi=40)
    # kept frames never exceed 2·max_frames while flying: 8 s at 10 fps is 81 ticks kept
    # before thinning, so the interval doubled at least twice
    assert len(animator.frames) <= 2 * 12 and animator.every >= 40
    assert animator.frames[-1].t_s == pytest.approx(episode.time_s)
    np.testing.assert_array_equal(animator.frames[-1].counts, episode.grid.counts)
    with Image.open(tmp_path / "f.gif") as gif:
        assert gif.n_frames == 12
        assert gif.size == (2 * round(6.0 * 40), 2 * round(2.5 * 40))   # 12 × 5 in
        first = np.asarray(gif.convert("RGB"))
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    # the middle panel (certainty map) changes as the sonars vote
    third = first.shape[1] // 3
    assert np.abs(first[:, third:2 * third].astype(int)
                  - last[:, third:2 * third].astype(int)).sum() > 0


def test_a_planner_without_histograms_is_animated(tmp_path):
    config = Config().with_overrides(["sim.time_limit_s=1"])
    world = load_world("room")
    animator = FlightAnimator(tmp_path / "vff.gif", world, world.goal, config,
                              planner_name="vff", max_frames=3, dpi=30, progress=False)
    run_episode(world, make_planner("vff", config), config, np.random.default_rng(0),
                record=False, recorders=[animator])
    with Image.open(tmp_path / "vff.gif") as gif:
        assert gif.n_frames == 3


def test_mp4_is_written_with_the_video_extra(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    _fly(tmp_path, "f.mp4", 2, max_frames=5, dpi=40)
    data = (tmp_path / "f.mp4").read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 1000


def test_bad_names_settings_and_a_missing_extra(tmp_path, monkeypatch):
    world, config = load_world("room"), Config()
    with pytest.raises(AnimationError, match=r"\.gif or \.mp4"):
        FlightAnimator(tmp_path / "f.png", world, world.goal, config)
    with pytest.raises(AnimationError, match="fps must be in"):
        FlightAnimator(tmp_path / "f.gif", world, world.goal, config, fps=0)
    with pytest.raises(AnimationError, match="max_frames must be >= 2"):
        FlightAnimator(tmp_path / "f.gif", world, world.goal, config, max_frames=1)
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    with pytest.raises(AnimationError, match=r"pip install 'sonarnav\[video\]'"):
        FlightAnimator(tmp_path / "f.mp4", world, world.goal, config)


def test_cli_animate(tmp_path, capsys):
    path = tmp_path / "f.gif"
    assert main(["fly", "--world", "room", "--time-limit", "1", "--animate", str(path),
                 "--out", str(tmp_path)]) == 0
    assert f"wrote {path}" in capsys.readouterr().out
    assert path.read_bytes()[:6] == b"GIF89a"
    assert main(["fly", "--world", "room", "--animate", str(tmp_path / "f.avi")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and ".gif or .mp4" in err
