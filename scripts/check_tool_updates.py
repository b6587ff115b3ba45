#!/usr/bin/env python3
"""Report which newer releases of the pinned development tools would fail the checks.

For each tool pinned in constraints.txt: find the newest release on the configured
package index, install it into a throwaway virtual environment beside the project's other
pins, run that tool's check from the repository root and print a table
(tool, pinned, newest, result, the first lines of a failure). The environment is built
once with the pins (`pip install -c constraints.txt -e ".[test]"`) and each tool is put
back to its pin after its check.

Not part of CI's pass/fail: a release can break a check and nothing here has changed.
It exits 0 whatever it finds (1 only if the environment cannot be built).

    python scripts/check_tool_updates.py                  # every tool
    python scripts/check_tool_updates.py --tools ruff mypy
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CONSTRAINTS = ROOT / "constraints.txt"
SUBSET = ["tests/test_geometry.py", "tests/test_sonar_oracle.py"]   # small, uses hypothesis

# tool: (the distributions upgraded together, the check run with the venv's tools)
TOOLS: dict[str, tuple[list[str], list[str]]] = {
    "ruff": (["ruff"], ["ruff", "check", "."]),
    "mypy": (["mypy"], ["mypy"]),
    "import-linter": (["import-linter"], ["lint-imports"]),
    "pytest": (["pytest"], ["python", "-m", "pytest", "-q", "-p", "no:cacheprovider", *SUBSET]),
    "hypothesis": (["hypothesis"], ["python", "-m", "pytest", "-q", "-p", "no:cacheprovider",
                                    *SUBSET]),
    "mutmut": (["mutmut"], ["mutmut", "--help"]),   # a mutation run takes hours: start it only
    "mkdocs": (["mkdocs", "mkdocs-material", "mkdocstrings", "mkdocstrings-python"],
               ["mkdocs", "build", "--strict", "--site-dir", "{tmp}/site"]),
}


def pins() -> dict[str, str]:
    """constraints.txt as {lower-case name: version}."""
    found = {}
    for line in CONSTRAINTS.read_text().splitlines():
        name, sep, version = line.split("#")[0].strip().partition("==")
        if sep:
            found[name.lower()] = version
    return found


def run(cmd: list[str], venv: Path, timeout: float = 1800) -> subprocess.CompletedProcess[str]:
    """``cmd`` in the repository root with the tools of ``venv`` first on the PATH."""
    env = {**os.environ, "VIRTUAL_ENV": str(venv),
           "PATH": f"{venv / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"}
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                          env=env)


def newest(name: str, venv: Path) -> str:
    """The newest release of ``name`` on the configured index ('?' if none is found)."""
    pip = [str(venv / "bin" / "python"), "-m", "pip"]
    out = run([*pip, "index", "versions", name], venv, timeout=300).stdout
    match = re.search(rf"^{re.escape(name)} \(([^)]+)\)", out, re.M | re.I)
    if match:
        return match.group(1)
    with tempfile.TemporaryDirectory() as tmp:          # older pip: download and read
        run([*pip, "download", "--quiet", "--no-deps", "-d", tmp, name], venv, timeout=600)
        files = [p.name for p in Path(tmp).iterdir()]
    stem = name.replace("-", "_").lower()
    versions = [f.split("-")[1] for f in files if f.lower().replace("-", "_").startswith(stem)]
    return versions[0] if versions else "?"


def first_lines(proc: subprocess.CompletedProcess[str], n: int = 4) -> str:
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    return " / ".join(lines[:n]).replace("|", "/")[:300]


def check(tool: str, pinned: dict[str, str], venv: Path, tmp: Path) -> list[str]:
    """One table row: tool, pinned, newest, result, first lines of a failure."""
    dists, cmd = TOOLS[tool]
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet"]
    latest = {d: newest(d, venv) for d in dists}
    others = tmp / "constraints-others.txt"                 # the pins of everything else
    others.write_text("".join(f"{name}=={v}\n" for name, v in pinned.items()
                              if name not in dists))
    wanted = [f"{d}=={v}" for d, v in latest.items() if v != "?"]
    row = [tool, " ".join(pinned.get(d, "-") for d in dists), " ".join(latest.values())]
    try:
        installed = run([*pip, "-c", str(others), *wanted], venv, timeout=900)
        if installed.returncode:
            return [*row, "cannot install beside the pins", first_lines(installed)]
        result = run([part.format(tmp=tmp) for part in cmd], venv)
        return [*row, "passes" if result.returncode == 0 else "fails",
                "" if result.returncode == 0 else first_lines(result)]
    finally:                                                # back to the pins
        run([*pip, "-c", str(CONSTRAINTS), *(f"{d}=={pinned[d]}" for d in dists
                                             if d in pinned)], venv, timeout=900)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     epilog="Exits 0 whatever the checks find.")
    parser.add_argument("--tools", nargs="+", choices=list(TOOLS), default=list(TOOLS),
                        metavar="TOOL", help=f"tools to check (default all: {', '.join(TOOLS)})")
    parser.add_argument("--venv", type=Path, help="build (or reuse) the environment here "
                        "instead of in a temporary folder")
    args = parser.parse_args(argv)
    pinned = pins()
    with tempfile.TemporaryDirectory(prefix="tool-updates-") as tmp_name:
        tmp = Path(tmp_name)
        venv = args.venv or tmp / "venv"
        if not (venv / "bin" / "python").exists():
            subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        print(f"installing the pins into {venv} ...", file=sys.stderr, flush=True)
        built = run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet",
                     "-c", str(CONSTRAINTS), "-e", ".[test]"], venv, timeout=3600)
        if built.returncode:
            print(f"cannot install the pins: {first_lines(built)}", file=sys.stderr)
            return 1
        rows = []
        for tool in args.tools:
            print(f"checking {tool} ...", file=sys.stderr, flush=True)
            rows.append(check(tool, pinned, venv, tmp))
    print("| tool | pinned | newest | result | first lines of the failure |")
    print("|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
