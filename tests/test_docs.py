"""The documentation: every ``sonarnav`` command it shows is accepted by the real argument
parser, a few cheap ones run, the README stays a short front door, and the site builds
with ``mkdocs build --strict``."""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from sonarnav.cli import build_parser
from sonarnav.planning import canonical_name
from sonarnav.world import list_worlds

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = sorted([README, *(ROOT / "docs").rglob("*.md")])
README_MAX_LINES = 150

# Fenced blocks in these languages (or none) are shell; others (python, yaml, …) are not.
SHELL = {"", "bash", "sh", "shell", "console"}
# Shown commands that are not meant to parse, each with its reason: (page, command start).
NOT_COMMANDS: dict[tuple[str, str], str] = {}
# Commands cheap enough to run: the sub-command words they start with.
CHEAP = {("planners",), ("worlds",), ("config", "show")}

FENCE = re.compile(r"^(?P<indent> *)(?P<fence>`{3,}|~{3,})(?P<lang>[\w+-]*)[^\n]*\n"
                   r"(?P<body>.*?)^(?P=indent)(?P=fence)[ \t]*$", re.M | re.S)
INLINE = re.compile(r"`(sonarnav [^`]+)`")
OPERATORS = {"&&", "||", ";", "|", "&", "(", ")"}
REDIRECT = re.compile(r"^[<>]+&?$")
COMMENT = re.compile(r"(^|\s)#.*$")


def fenced_lines(text: str) -> list[str]:
    """The logical lines of the shell code blocks of a Markdown text (``\\`` continuations
    joined, prompts dropped)."""
    lines = []
    for block in FENCE.finditer(text):
        if block["lang"].lower() not in SHELL:
            continue
        body = block["body"].replace("\\\n", " ")
        for line in body.splitlines():
            line = line.strip()
            lines.append(line[2:] if line.startswith("$ ") else line)
    return lines


def sonarnav_commands(line: str) -> list[list[str]]:
    """The ``sonarnav …`` (or ``python -m sonarnav …``) commands of one shell line, as
    argument lists: split at ``&&``, ``;``, pipes and brackets, with comments and
    redirections (``> FILE``) removed."""
    lexer = shlex.shlex(COMMENT.sub("", line), posix=True, punctuation_chars=True)
    lexer.whitespace_split = True
    lexer.commenters = ""
    commands: list[list[str]] = [[]]
    tokens = iter(lexer)
    for token in tokens:
        if token in OPERATORS:
            commands.append([])
        elif REDIRECT.match(token):
            next(tokens, None)                  # the redirection's target
        else:
            commands[-1].append(token)
    found = []
    for words in commands:
        if words[:1] == ["sonarnav"]:
            found.append(words[1:])
        elif words[:3] in (["python", "-m", "sonarnav"], ["python3", "-m", "sonarnav"]):
            found.append(words[3:])
    return found


def documented_commands() -> list[tuple[str, list[str]]]:
    """``(page, argv)`` of every command in the shell blocks of README.md and docs/, and
    of the inline ``sonarnav …`` code of README.md (the front door shows them in a table)."""
    found = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        name = page.relative_to(ROOT).as_posix()
        lines = fenced_lines(text)
        if page == README:
            lines += INLINE.findall(text)
        for line in lines:
            for argv in sonarnav_commands(line):
                if (name, argv) not in found:
                    found.append((name, argv))
    return found


COMMANDS = documented_commands()


def _id(item: tuple[str, list[str]]) -> str:
    page, argv = item
    return f"{page}: sonarnav {' '.join(argv)}"[:120]


def test_the_docs_show_commands():
    assert len(COMMANDS) >= 40, "fewer documented commands than expected: is the parser of "\
        "the code blocks broken?"
    assert any(page == "README.md" for page, _ in COMMANDS)


@pytest.mark.parametrize("item", COMMANDS, ids=[_id(c) for c in COMMANDS])
def test_documented_command_is_accepted_by_the_parser(item, capsys):
    page, argv = item
    key = next((k for k in NOT_COMMANDS if k[0] == page
                and " ".join(argv).startswith(k[1])), None)
    if key is not None:
        pytest.skip(NOT_COMMANDS[key])
    refused = None
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        refused = exc.code
    if refused is not None:
        pytest.fail(f"{page}: `sonarnav {shlex.join(argv)}` is refused by the parser "
                    f"(exit {refused}): {capsys.readouterr().err.strip()}", pytrace=False)
    # planner and built-in world names must exist too (a file path is not checked)
    for name in [*(getattr(args, "planners", None) or []),
                 *([args.planner] if getattr(args, "planner", None) else [])]:
        canonical_name(name)
    names = {info.name for info in list_worlds()}
    worlds = [*(getattr(args, "worlds", None) or []),
              *([args.world] if isinstance(getattr(args, "world", None), str) else [])]
    for world in worlds:
        if "/" not in world and "." not in world:
            assert world in names, f"{page}: unknown built-in world {world!r}"


def _cheap(argv: list[str]) -> bool:
    words = tuple(a for a in argv if not a.startswith("-"))
    return any(words[:len(c)] == c and (len(words) == len(c) or c == ("config", "show"))
               for c in CHEAP) and "--show" not in argv and "--out" not in argv


CHEAP_COMMANDS = sorted({tuple(argv) for _, argv in COMMANDS if _cheap(argv)})


def test_some_cheap_commands_are_documented():
    assert ("planners",) in CHEAP_COMMANDS
    assert ("worlds",) in CHEAP_COMMANDS
    assert ("config", "show") in CHEAP_COMMANDS


@pytest.mark.parametrize("argv", CHEAP_COMMANDS, ids=[" ".join(a) for a in CHEAP_COMMANDS])
def test_cheap_documented_command_runs(argv, tmp_path):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", NUMBA_CACHE_DIR=str(tmp_path / "nb"))
    done = subprocess.run([sys.executable, "-m", "sonarnav", *argv], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip()


def test_readme_is_a_short_front_door():
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= README_MAX_LINES
    assert "../shared" not in text
    assert "python -m pip install . && sonarnav fly --world fig3-1 --out out" in text
    assert 'python -m pip install -c constraints.txt -e ".[test]" && python -m pytest' in text


def test_local_links_and_images_of_the_readme_exist():
    text = README.read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)\s#]+)(?:#[^)]*)?\)", text)
    local = [t for t in targets if "://" not in t]
    assert local
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, missing


def test_the_site_builds_strictly(tmp_path):
    for module in ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python"):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{module} is not installed: the docs extra "
                        "(python -m pip install -e '.[docs]') builds the site")
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", NO_MKDOCS_2_WARNING="1",
               NUMBA_CACHE_DIR=str(tmp_path / "nb"))
    site = tmp_path / "site"
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file",
         str(ROOT / "mkdocs.yml"), "--site-dir", str(site)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600,
        stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (site / "index.html").is_file()
    assert (site / "configuration" / "index.html").is_file()
    assert (site / "performance" / "index.html").is_file()
    for excluded in ("scripts", "hooks.py"):
        assert not (site / excluded).exists(), excluded
