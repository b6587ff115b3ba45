"""The suite's own guard (``conftest.pytest_sessionfinish``) fails a run whose tests
write outside their temporary folders."""

import subprocess
import sys
import uuid
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

INNER_CONFTEST = """
import importlib.util
spec = importlib.util.spec_from_file_location("suite_conftest", {conftest!r})
suite = importlib.util.module_from_spec(spec)
spec.loader.exec_module(suite)
pytest_sessionstart = suite.pytest_sessionstart
pytest_sessionfinish = suite.pytest_sessionfinish
"""


def test_a_test_that_writes_into_the_checkout_fails_the_run(tmp_path):
    planted = REPO / f"planted-{uuid.uuid4().hex}.txt"
    (tmp_path / "conftest.py").write_text(
        INNER_CONFTEST.format(conftest=str(REPO / "tests" / "conftest.py")))
    (tmp_path / "test_planted.py").write_text(
        f"def test_writes():\n    open({str(planted)!r}, 'w').write('x')\n")
    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    try:
        run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                              str(tmp_path)], cwd=tmp_path, capture_output=True, text=True,
                             timeout=300)
    finally:
        planted.unlink(missing_ok=True)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "wrote outside tmp_path" in run.stdout and planted.name in run.stdout
