"""`sonarnav companion --record`: a flight over MAVLink written as the simulator writes
one, less the truth; the recording follows from what the companion knew (its final map,
its believed pose, its decisions), never from the simulated vehicle's truth."""

import collections
import itertools
import math

import numpy as np
import pytest

from sonarnav import Config, load_world
from sonarnav.mavlink.reference import fly_over_memory
from sonarnav.recording.mcap_recorder import (
    McapRecorder,
    grid_from_message,
    read_recording,
    recording_metadata,
)
from test_mcap import EXPECTED_SCHEMAS

pytest.importorskip("mcap.reader")
pytest.importorskip("pymavlink")

TRUTH_TOPICS = {"/map/truth", "/truth/pose", "/truth/path"}
POSE_PERIOD_S = 0.05


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """fig3-1 with vfh-star, seed 1, over the in-memory MAVLink link (it reaches the goal
    at 12.62 s), the companion recording."""
    config = Config()
    world = load_world("fig3-1")
    path = tmp_path_factory.mktemp("companion") / "flight.mcap"
    recorder = McapRecorder(path, None, world.goal, config, pose_period_s=POSE_PERIOD_S,
                            metadata={"planner": "vfh-star", "source": "test"})
    episode, _, companion = fly_over_memory(world, "vfh-star", config, 1,
                                                  recorder=recorder)
    reference, _, _ = fly_over_memory(world, "vfh-star", config, 1)
    return path, episode, reference, companion, list(read_recording(path))


def test_it_has_the_simulator_s_topics_but_the_truth(recorded):
    path, *_, messages = recorded
    topics = {m.topic: m.schema for m in messages}
    assert topics == {t: s for t, s in EXPECTED_SCHEMAS.items() if t not in TRUTH_TOPICS}
    metadata = recording_metadata(path)
    assert "world" not in metadata and metadata["outcome"] == "reached"
    assert metadata["planner"] == "vfh-star" and metadata["source"] == "test"


def test_recording_does_not_change_the_flight(recorded):
    _, episode, reference, *_ = recorded
    assert (episode.outcome, episode.time_s, episode.path_length_m, episode.steps) == (
        reference.outcome, reference.time_s, reference.path_length_m, reference.steps)


def test_it_holds_what_the_companion_knew(recorded):
    """Its last map is the companion's map, cell for cell; its last pose the companion's
    belief; one command per decision, each the planner's; poses at the first state of
    every 0.05 s of the vehicle's time."""
    *_, companion, messages = recorded
    by_topic = collections.defaultdict(list)
    for m in messages:
        by_topic[m.topic].append(m)
    counts, _ = grid_from_message(by_topic["/map/certainty"][-1].message, "certainty")
    np.testing.assert_array_equal(counts, companion.autopilot.grid.counts)
    last = by_topic["/vehicle/pose"][-1].message["pose"]["position"]
    belief = companion.autopilot.state
    assert (last["x"], last["y"]) == (belief.x, belief.y)
    assert len(by_topic["/planner/command"]) == companion.decisions
    periods = [math.floor(m.t_s / POSE_PERIOD_S + 1e-9) for m in by_topic["/vehicle/pose"]]
    assert all(b > a for a, b in itertools.pairwise(periods[:-1]))   # the last: at the end
    assert by_topic["/episode"][0].message["message"].startswith("reached after")
    assert len(by_topic["/sonar/forward/range"]) > 0 and len(by_topic["/sonar/pan/range"]) > 0


def test_the_figure_of_a_recording_draws_without_the_truth(recorded, tmp_path):
    from sonarnav.plotting.recording import recording_figure
    figure = recording_figure(recorded[0])
    figure.savefig(tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 10_000


@pytest.mark.parametrize("name, says", [("flight.txt", "must end in .mcap"),
                                        ("folder.mcap", "is a directory")])
def test_a_bad_record_file_is_one_line_before_connecting(name, says, tmp_path, capsys,
                                                         monkeypatch):
    from sonarnav.cli import main
    from sonarnav.mavlink import link

    def no_link(*args, **kwargs):
        raise AssertionError("connected before the options were checked")

    monkeypatch.setattr(link, "connect", no_link)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "folder.mcap").mkdir()
    assert main(["companion", "--connect", "udpout:127.0.0.1:9", "--goal", "12", "9",
                 "--bounds", "0", "0", "14", "11", "--record", name]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sonarnav: error: --record"), err
    assert says in err, err
