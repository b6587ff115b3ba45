"""The shape of the ``sonarnav.cli`` package: imports run one way (``__init__`` → command
modules → ``common``), sonarnav imports sit at module top except the few kept lazy for
start-up time, and ``sonarnav --help`` loads none of those."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import sonarnav.cli

CLI = Path(sonarnav.cli.__file__).parent
COMMAND_MODULES = ("flight", "worlds", "planners", "montecarlo", "bench", "config",
                   "mavlink")
# imported inside functions on purpose: matplotlib, tqdm and scipy.stats cost start-up time;
# sonarnav.mavlink's link, vehicle and companion need an optional extra (pymavlink)
LAZY = {"tqdm", "sonarnav.plotting", "sonarnav.plotting.report", "sonarnav.plotting.animation",
        "sonarnav.evaluation.summary", "sonarnav.mavlink.link", "sonarnav.mavlink.vehicle",
        "sonarnav.mavlink.companion"}


def _imports(path: Path) -> tuple[set[str], set[str]]:
    """Modules imported at module level and inside functions."""
    top, inner = set(), set()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            for sub in ast.walk(node):
                if isinstance(sub, ast.ImportFrom) and sub.module:
                    inner.add(sub.module)
                elif isinstance(sub, ast.Import):
                    inner.update(alias.name for alias in sub.names)
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.module == "sonarnav.cli":
            top.update(f"sonarnav.cli.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            top.add(node.module)
        elif isinstance(node, ast.Import):
            top.update(alias.name for alias in node.names)
    return top, inner


def _cli_modules(names: set[str]) -> set[str]:
    return {n.removeprefix("sonarnav.cli.") for n in names
            if n.startswith("sonarnav.cli.")}


@pytest.mark.parametrize("module", COMMAND_MODULES)
def test_command_modules_import_only_common_among_the_cli(module):
    top, inner = _imports(CLI / f"{module}.py")
    assert _cli_modules(top) <= {"common", "paths"}
    assert not _cli_modules(inner)


def test_paths_imports_only_common_among_the_cli():
    top, inner = _imports(CLI / "paths.py")
    assert _cli_modules(top) == {"common"} and not inner


def test_common_imports_no_cli_module_and_init_imports_every_command_module():
    top, inner = _imports(CLI / "common.py")
    assert not _cli_modules(top | inner)
    top, inner = _imports(CLI / "__init__.py")
    assert _cli_modules(top) == {*COMMAND_MODULES, "common"} and not inner


@pytest.mark.parametrize("module", [*COMMAND_MODULES, "common", "__init__"])
def test_function_level_imports_are_only_the_lazy_ones(module):
    _, inner = _imports(CLI / f"{module}.py")
    assert inner <= LAZY


def test_help_loads_neither_matplotlib_nor_tqdm_nor_scipy_stats_nor_an_extra():
    code = ("import sys, sonarnav.cli\n"
            "try:\n    sonarnav.cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('matplotlib', 'tqdm', 'scipy.stats', 'dask', 'mcap', "
            "'imageio_ffmpeg', 'gymnasium', 'pymavlink') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.strip().splitlines()[-1] == "[]"
