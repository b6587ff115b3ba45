"""The bad-input corpus (tests/data/bad_inputs): every case is refused with exit status 2
and one line on stderr matching its expected message, and never flies or writes output.

``make_corpus.py`` in that folder writes the files and ``cases.jsonl``; the corpus covers
shape worlds, ROS maps and their images, ASCII maps, config files (YAML and TOML), every
parameter through ``--set``, tasks CSV files, results DBs and command-line numbers.
"""

import json
import re
import shutil
from pathlib import Path

import pytest

from sonarnav.cli import main

CORPUS = Path(__file__).parent / "data" / "bad_inputs"
CASES = [json.loads(line) for line in (CORPUS / "cases.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    """A copy of the corpus, so that no case can change the checked-in files."""
    copy = tmp_path_factory.mktemp("corpus") / "bad_inputs"
    shutil.copytree(CORPUS, copy)
    return copy


def test_the_corpus_is_large_and_covers_every_entry_point():
    assert len(CASES) >= 200
    kinds = {case["id"].split("-")[0] for case in CASES}
    assert kinds == {"world", "config", "set", "cli", "tasks", "db"}


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_bad_input_is_refused_in_one_line(case, corpus, tmp_path, capsys):
    argv = [a.replace("{corpus}", str(corpus)).replace("{tmp}", str(tmp_path))
            for a in case["argv"]]
    if argv[0] == "fly":
        argv += ["--out", str(tmp_path / "out"), "--time-limit", "1"] \
            if "--time-limit" not in argv else ["--out", str(tmp_path / "out")]
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1 and err.startswith("sonarnav: error: "), err
    assert re.search(case["match"], err), err
    assert not (tmp_path / "out").exists()
    assert not (tmp_path / "r.db").exists()
