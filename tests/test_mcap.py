"""MCAP recordings: read back with the mcap reader, the topics, schemas, message counts and
contents follow from the flight; recording never changes it; the CLI options."""

import collections
import itertools
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.cli import main
from sonarnav.recording.mcap_recorder import (
    McapRecorder,
    RecordingError,
    grid_from_message,
    read_recording,
    recording_metadata,
)

mcap_reader = pytest.importorskip("mcap.reader")

EXPECTED_SCHEMAS = {
    "/tf": "foxglove.FrameTransform", "/map/truth": "foxglove.Grid",
    "/map/certainty": "foxglove.Grid", "/vehicle/pose": "foxglove.PoseInFrame",
    "/vehicle/path": "foxglove.PosesInFrame", "/goal": "foxglove.PoseInFrame",
    "/sonar/forward/range": "foxglove.LaserScan", "/sonar/pan/range": "foxglove.LaserScan",
    "/sonar/forward/beam": "foxglove.SceneUpdate", "/sonar/pan/beam": "foxglove.SceneUpdate",
    "/planner/command": "sonarnav.Command", "/planner/histogram": "sonarnav.PolarHistogram",
    "/planner/scene": "foxglove.SceneUpdate", "/episode": "foxglove.Log",
    "/truth/pose": "foxglove.PoseInFrame", "/truth/path": "foxglove.PosesInFrame",
}
GRID_PERIOD_S, POSE_PERIOD_S = 0.5, 0.05


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """A 6 s VFH* flight in fig3-1, recorded, with its trace."""
    config = Config().with_overrides(["sim.time_limit_s=6"])
    world = load_world("fig3-1")
    path = tmp_path_factory.mktemp("mcap") / "flight.mcap"
    recorder = McapRecorder(path, world, world.goal, config, grid_period_s=GRID_PERIOD_S,
                            pose_period_s=POSE_PERIOD_S, metadata={"planner": "vfh-star"})
    episode = run_episode(world, make_planner("vfh-star", config), config,
                          np.random.default_rng(4), recorders=[recorder])
    messages = list(read_recording(path))
    assert recorder.counts == collections.Counter(m.topic for m in messages)
    return path, episode, world, config, messages


def test_topics_and_schemas(flight):
    path, *_ = flight
    with path.open("rb") as stream:
        summary = mcap_reader.make_reader(stream).get_summary()
    schemas = {s.id: s for s in summary.schemas.values()}
    topics = {c.topic: schemas[c.schema_id] for c in summary.channels.values()}
    assert {t: s.name for t, s in topics.items()} == EXPECTED_SCHEMAS
    for channel in summary.channels.values():
        assert channel.message_encoding == "json"
    for schema in schemas.values():
        assert schema.encoding == "jsonschema"
        assert json.loads(schema.data)["title"] == schema.name


def test_message_counts_follow_the_flight(flight):
    _, episode, _, config, messages = flight
    trace = episode.trace
    counts = collections.Counter(m.topic for m in messages)
    readings = collections.Counter(r.sonar for r in trace.readings)
    ticks = len(trace.t) - 1                   # the last sample is the state after the end
    dt = config.sim.physics_dt_s
    pose_every, grid_every = round(POSE_PERIOD_S / dt), round(GRID_PERIOD_S / dt)
    poses = ticks // pose_every + 1 + (ticks % pose_every != 0)
    grids = ticks // grid_every + 1 + (ticks % grid_every != 0)
    assert counts["/sonar/forward/range"] == counts["/sonar/forward/beam"] == readings["forward"]
    assert counts["/sonar/pan/range"] == counts["/sonar/pan/beam"] == readings["pan"]
    assert counts["/planner/command"] == counts["/planner/scene"] == episode.steps
    assert counts["/planner/histogram"] == episode.steps
    assert counts["/vehicle/pose"] == counts["/truth/pose"] == poses
    assert counts["/map/certainty"] == counts["/vehicle/path"] == counts["/truth/path"] == grids
    # map→odom and odom→base_link per pose, base_link→sonar per reading, sonar_down once
    assert counts["/tf"] == 2 * poses + len(trace.readings) + 1
    assert counts["/map/truth"] == counts["/goal"] == counts["/episode"] == 1


def test_timestamps_are_simulated_time_and_never_go_back(flight):
    _, episode, *_, messages = flight
    times = [m.t_s for m in messages]
    assert times[0] == 0.0
    assert all(b >= a for a, b in itertools.pairwise(times))
    assert times[-1] == pytest.approx(episode.time_s, abs=1e-9)
    for m in messages:
        stamp = m.message.get("timestamp")
        if stamp is not None:
            assert stamp["sec"] + stamp["nsec"] * 1e-9 == pytest.approx(m.t_s, abs=1e-9)


def test_contents_match_the_flight(flight):
    path, episode, world, _, messages = flight
    trace = episode.trace
    by_topic = collections.defaultdict(list)
    for m in messages:
        by_topic[m.topic].append(m)
    truth, geometry = grid_from_message(by_topic["/map/truth"][0].message, "occupancy")
    assert geometry == world.geometry
    np.testing.assert_array_equal(truth == 100, world.occupied)
    final = by_topic["/map/certainty"][-1].message
    counts, geometry = grid_from_message(final, "certainty")
    assert geometry == episode.grid.geometry
    np.testing.assert_array_equal(counts, episode.grid.counts)
    occupancy, _ = grid_from_message(final, "occupancy")
    np.testing.assert_array_equal(occupancy == 100, episode.grid.occupied)
    np.testing.assert_array_equal(occupancy == 0, episode.grid.counts < Config().grid.initial)
    assert {-1, 0, 100} == set(np.unique(occupancy))
    last = by_topic["/vehicle/pose"][-1].message["pose"]["position"]
    assert (last["x"], last["y"]) == pytest.approx((trace.x[-1], trace.y[-1]))
    scans = by_topic["/sonar/pan/range"]
    pans = [r for r in trace.readings if r.sonar == "pan"]
    for scan, reading in zip(scans, pans, strict=True):
        if math.isfinite(reading.range_m):
            assert set(scan.message["ranges"]) == {reading.range_m}
            assert scan.message["end_angle"] == -scan.message["start_angle"] > 0
        else:
            assert scan.message["ranges"] == []
    decisions = trace.decisions
    for command, record in zip(by_topic["/planner/command"], decisions, strict=True):
        assert command.t_s == pytest.approx(record.t_s)
        assert command.message["heading"] == record.decision.command.heading
        assert command.message["speed"] == record.decision.command.speed
    histogram = by_topic["/planner/histogram"][0].message
    assert len(histogram["primary"]) == Config().planner.n_sectors
    log = by_topic["/episode"][0].message
    assert log["message"].startswith(episode.outcome)
    metadata = recording_metadata(path)
    assert metadata["outcome"] == episode.outcome and metadata["planner"] == "vfh-star"
    assert json.loads(metadata["config"])["sim"]["time_limit_s"] == 6


def test_sonar_frames_turn_with_the_pan(flight):
    _, episode, *_, messages = flight
    pans = [r for r in episode.trace.readings if r.sonar == "pan"]
    transforms = [m.message for m in messages if m.topic == "/tf"
                  and m.message["child_frame_id"] == "sonar_pan"]
    assert len(transforms) == len(pans)
    yaws = [2 * math.atan2(t["rotation"]["z"], t["rotation"]["w"]) for t in transforms]
    assert max(yaws) - min(yaws) > math.radians(150)       # the ±90° sweep
    assert {t["parent_frame_id"] for t in transforms} == {"base_link"}


def test_recording_does_not_change_the_flight(flight):
    _, episode, world, config, _ = flight
    again = run_episode(world, make_planner("vfh-star", config), config,
                        np.random.default_rng(4), record=False)
    assert again.stats.row() | {"decision_time_mean_s": 0, "decision_time_p95_s": 0} == \
        episode.stats.row() | {"decision_time_mean_s": 0, "decision_time_p95_s": 0}


def test_bad_rates_and_a_missing_extra_are_one_line_errors(tmp_path, monkeypatch):
    world, config = load_world("room"), Config()
    with pytest.raises(RecordingError, match="grid_period_s must be a positive"):
        McapRecorder(tmp_path / "x.mcap", world, world.goal, config, grid_period_s=0)
    monkeypatch.setitem(sys.modules, "mcap", None)
    monkeypatch.setitem(sys.modules, "mcap.writer", None)
    with pytest.raises(RecordingError, match=r"pip install 'sonarnav\[record\]'"):
        McapRecorder(tmp_path / "x.mcap", world, world.goal, config)


def test_cli_fly_record(tmp_path, capsys):
    path = tmp_path / "f.mcap"
    assert main(["fly", "--world", "room", "--time-limit", "2", "--record", str(path),
                 "--out", str(tmp_path), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert str(path) in result["figures"]
    assert recording_metadata(path)["outcome"] == result["outcome"]
    assert main(["fly", "--world", "room", "--record", str(tmp_path / "f.bag")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--record" in err and "must end in .mcap" in err


def test_cli_montecarlo_records_each_failure(tmp_path, capsys):
    folder = tmp_path / "failures"
    assert main(["montecarlo", "--worlds", "course-a", "--planners", "vfh", "--runs", "3",
                 "--workers", "1", "--time-limit", "15", "--db", str(tmp_path / "r.db"),
                 "--record-failures", str(folder), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    from sonarnav.evaluation.store import ResultStore

    with ResultStore(tmp_path / "r.db", create=False) as store:
        rows = store.episodes(summary["experiment_id"])
    failed = [r for r in rows if r["outcome"] != "reached"]
    assert failed, "the test needs at least one failed episode"
    assert sorted(summary["recordings"]) == sorted(str(p) for p in folder.iterdir())
    assert len(summary["recordings"]) == len(failed)
    for row in failed:
        (path,) = [p for p in folder.iterdir() if row["task_id"].replace("#", "_") in p.name]
        metadata = recording_metadata(path)
        assert metadata["outcome"] == row["outcome"] and metadata["seed"] == str(row["seed"])


def test_cli_montecarlo_refuses_record_failures_without_the_extra(tmp_path, capsys,
                                                                  monkeypatch):
    monkeypatch.setitem(sys.modules, "mcap", None)
    db = tmp_path / "r.db"
    assert main(["montecarlo", "--worlds", "room", "--planners", "vfh", "--runs", "1",
                 "--workers", "1", "--db", str(db), "--record-failures",
                 str(tmp_path / "f")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--record-failures needs the optional MCAP extra" in err
    assert not db.exists()                      # refused before anything ran


def test_a_file_that_is_not_mcap_is_a_one_line_error(tmp_path):
    path = tmp_path / "bad.mcap"
    path.write_text("not an MCAP file")
    with pytest.raises(RecordingError, match="bad.mcap is not a readable MCAP file"):
        list(read_recording(path))


def test_the_route_of_vfh_star_global_is_recorded(tmp_path):
    """Its path and sub-goal at every decision, equal to the decision records'."""
    world = load_world(Path(__file__).parent / "data" / "dead_end.yaml")
    config = Config().with_overrides(["sim.time_limit_s=6"])
    path = tmp_path / "route.mcap"
    recorder = McapRecorder(path, world, world.goal, config, grid_period_s=GRID_PERIOD_S,
                            pose_period_s=POSE_PERIOD_S)
    episode = run_episode(world, make_planner("vfh-star-global", config), config,
                          np.random.default_rng(1), recorders=[recorder])
    messages = list(read_recording(path, topics=["/route/path", "/route/subgoal"]))
    routes = [m for m in messages if m.topic == "/route/path"]
    subgoals = [m for m in messages if m.topic == "/route/subgoal"]
    decisions = episode.trace.decisions
    assert len(routes) == len(subgoals) == len(decisions) > 0
    for message, sub, decision in zip(routes, subgoals, decisions, strict=True):
        record = decision.decision.record
        xy = [(p["position"]["x"], p["position"]["y"]) for p in message.message["poses"]]
        assert xy == [tuple(map(float, row)) for row in record.route.path]
        position = sub.message["pose"]["position"]
        assert (position["x"], position["y"]) == record.subgoal


def test_rep_105_frames_carry_the_correction_and_the_truth_its_own_channel(tmp_path):
    """On an estimated pose, map → odom → base_link composes to the believed pose, and
    /truth/pose is the true one; odom → base_link is continuous (the odometry alone)."""
    config = Config().with_overrides(["sim.time_limit_s=4", "localization.method=nn-correction",
                                      "odometry.preset=poor"])
    world = load_world("fig3-1")
    path = tmp_path / "estimated.mcap"
    recorder = McapRecorder(path, world, world.goal, config, pose_period_s=POSE_PERIOD_S)
    episode = run_episode(world, make_planner("vfh-star", config), config,
                          np.random.default_rng(4), recorders=[recorder])
    frames: dict[tuple[float, str], dict] = {}
    poses: dict[str, list[dict]] = collections.defaultdict(list)
    for m in read_recording(path, topics=["/tf", "/vehicle/pose", "/truth/pose"]):
        if m.topic == "/tf" and m.message["parent_frame_id"] in ("map", "odom"):
            frames[(m.t_s, m.message["child_frame_id"])] = m.message
        elif m.topic != "/tf":
            poses[m.topic].append(m)

    def planar(message):
        x, y = message["translation"]["x"], message["translation"]["y"]
        q = message["rotation"]
        return x, y, 2 * math.atan2(q["z"], q["w"])

    steps = []
    for believed in poses["/vehicle/pose"]:
        mx, my, myaw = planar(frames[(believed.t_s, "odom")])
        ox, oy, _ = planar(frames[(believed.t_s, "base_link")])
        composed = (mx + math.cos(myaw) * ox - math.sin(myaw) * oy,
                    my + math.sin(myaw) * ox + math.cos(myaw) * oy)
        at = believed.message["pose"]["position"]
        assert composed == pytest.approx((at["x"], at["y"]), abs=1e-9)
        steps.append((ox, oy))
    truth = poses["/truth/pose"][-1].message["pose"]["position"]
    assert (truth["x"], truth["y"]) == pytest.approx((episode.trace.x[-1], episode.trace.y[-1]))
    assert (at["x"], at["y"]) != pytest.approx((truth["x"], truth["y"]), abs=1e-3)
    jumps = [math.dist(a, b) for a, b in itertools.pairwise(steps)]
    assert max(jumps) < 2.0 * POSE_PERIOD_S                 # at most 2 m/s: no jumps in odom
