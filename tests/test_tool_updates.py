"""scripts/check_tool_updates.py (not in CI's pass/fail path itself): it starts, and every
distribution it upgrades is pinned in constraints.txt, so the table cannot drift from
the pins."""

import importlib.util
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "check_tool_updates.py"


def _script():
    spec = importlib.util.spec_from_file_location("check_tool_updates", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_tool_it_upgrades_is_pinned():
    script = _script()
    pins = script.pins()
    assert {"ruff", "mypy", "import-linter", "pytest", "hypothesis", "mutmut",
            "mkdocs"} <= set(script.TOOLS)
    for dists, _ in script.TOOLS.values():
        assert all(dist in pins for dist in dists), dists


def test_help_names_the_tools_filter():
    run = subprocess.run([sys.executable, "-B", str(SCRIPT), "--help"], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0 and "--tools" in run.stdout
