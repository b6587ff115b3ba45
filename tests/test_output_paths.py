"""Every output path is checked before any work: a bad one is refused at once, with a
line that names the option, and nothing is flown."""

import pytest

from sonarnav.cli import main
from sonarnav.sim.simulator import Simulator


@pytest.fixture(autouse=True)
def no_flight(monkeypatch):
    """Any episode started is a failure of the check's order."""
    def refuse(*args, **kwargs):
        raise AssertionError("an episode started before the output path was checked")

    monkeypatch.setattr(Simulator, "reset", refuse)


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("the user's notes\n")
    return path


CASES = [
    # (argv, option, what the message says)
    (["fly", "--animate", "/proc/nope/f.gif"], "--animate", "cannot write"),
    (["fly", "--animate", "/proc/nope/f.mp4"], "--animate", "cannot write"),
    (["fly", "--animate", "{tmp}/f.avi"], "--animate", "must end in .gif or .mp4"),
    (["fly", "--record", "{tmp}/f.json"], "--record", "must end in .mcap"),
    (["fly", "--record", "{tmp}"], "--record", "must end in .mcap"),
    (["fly", "--out", "{file}"], "--out", "is not a directory"),
    (["compare", "--out", "{file}"], "--out", "is not a directory"),
    (["survey", "--out", "/proc/zz"], "--out", "cannot write"),
    (["montecarlo", "--worlds", "course-a", "--runs", "1", "--workers", "1",
      "--record-failures", "{file}", "--db", "{tmp}/m.db"], "--record-failures",
     "is not a directory"),
    (["montecarlo", "--worlds", "course-a", "--runs", "1", "--workers", "1",
      "--db", "{tmp}"], "--db", "is a directory"),
    (["montecarlo", "--worlds", "course-a", "--runs", "1", "--workers", "1",
      "--db", "/proc/nope/m.db"], "--db", "cannot write"),
    (["report", "{tmp}/m.db", "--config-out", "/proc/x/c.yaml"], "--config-out",
     "cannot write"),
    (["report", "{tmp}/m.db", "--config-out", "{tmp}/c.ini"], "--config-out",
     "must end in .yaml or .yml or .toml"),
    (["report", "{tmp}/m.db", "--out", "{file}"], "--out", "is not a directory"),
    (["reproduce", "--runs", "1", "--workers", "1", "--out", "{file}"], "--out",
     "is not a directory"),
    (["worlds", "generate", "--family", "office", "--seed", "1", "--out", "{file}"], "--out",
     "is not a directory"),
    (["worlds", "--show", "room", "--out", "{tmp}/w.bmp"], "--out", "must end in .png"),
    (["bench", "--quick", "--out", "{tmp}/b.txt"], "--out", "must end in .json"),
]


@pytest.mark.parametrize(("argv", "option", "says"), CASES,
                         ids=[f"{c[0][0]} {c[1]} {i}" for i, c in enumerate(CASES)])
def test_bad_output_path_is_refused_before_any_work(argv, option, says, tmp_path, a_file,
                                                    capsys):
    argv = [a.format(tmp=tmp_path, file=a_file) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"sonarnav: error: {option} ")
    assert says in err
    assert a_file.read_text() == "the user's notes\n"         # nothing clobbered


def test_a_good_output_path_is_accepted_and_nothing_is_left_behind(tmp_path):
    from sonarnav.cli.paths import output_file, output_folder

    assert output_folder(str(tmp_path / "a" / "b"), "--out") == tmp_path / "a" / "b"
    assert output_file(str(tmp_path / "c" / "f.gif"), "--animate", (".gif",)).name == "f.gif"
    (tmp_path / "d").mkdir()
    assert output_folder(str(tmp_path / "d"), "--out") == tmp_path / "d"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]         # probes are gone
    assert list((tmp_path / "d").iterdir()) == []
