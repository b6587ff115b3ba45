"""Same seed, same flight, on any CPU: nothing in the core depends on how the machine
computes what IEEE 754 leaves open, and the recorded flights repeat with the machine's
optional instruction sets switched off.

* The source check: outside ``plotting/`` (figures only), no module calls a C library or
  NumPy function whose last bit depends on the CPU (sin, cos, exp, atan2, hypot, ``**``,
  matrix products, …); ``sonarnav.detmath`` has the ones that do not.
* The restricted run: the golden episodes (``tests/golden_episodes.py``) flown in a fresh
  interpreter with NumPy's SIMD kernels off (``NPY_DISABLE_CPU_FEATURES``), glibc's FMA
  and AVX variants off (``GLIBC_TUNABLES``), OpenBLAS on its most basic kernels and
  Numba compiling for a generic x86-64 without FMA or AVX: what a CPU without AVX2 or
  AVX-512 would do. Every fingerprint must equal the recorded one, which was recorded
  with all of them on.
"""

import ast
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "sonarnav"
FIGURES_ONLY = {"plotting"}          # packages whose numbers only reach a picture

MATH_FORBIDDEN = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "expm1",
                  "log", "log1p", "log2", "log10", "pow", "hypot", "dist", "sinh", "cosh",
                  "tanh", "asinh", "acosh", "atanh", "erf", "erfc", "gamma", "lgamma",
                  "cbrt", "exp2"}
NUMPY_FORBIDDEN = {"sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "exp",
                   "exp2", "expm1", "log", "log1p", "log2", "log10", "power",
                   "float_power", "hypot", "sinh", "cosh", "tanh", "arcsinh", "arccosh",
                   "arctanh", "cbrt", "sinc", "logaddexp", "logaddexp2", "dot", "vdot",
                   "inner", "outer", "matmul", "tensordot", "einsum", "linalg", "angle"}
EXACT_MARK = "# exact in any order"      # a product of whole numbers, or a 0/1 table


def offences(path: Path) -> list[str]:
    """Lines of ``path`` that compute something whose bits depend on the CPU."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    found = []
    for node in ast.walk(ast.parse(text)):
        where = f"{path.relative_to(SRC)}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            module, name = node.value.id, node.attr
            if (module == "math" and name in MATH_FORBIDDEN) or (
                    module in ("np", "numpy") and name in NUMPY_FORBIDDEN):
                found.append(f"{where}: {module}.{name}")
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            # int ** int is exact; anything else is the C library's pow (even x ** 2)
            if not (isinstance(node.left, ast.Constant) and type(node.left.value) is int):
                found.append(f"{where}: {ast.unparse(node)}")
        elif (isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult)
              and EXACT_MARK not in lines[node.lineno - 1]):
            found.append(f"{where}: {ast.unparse(node)} (BLAS)")
    return sorted(found, key=lambda line: int(line.split(":")[1]))


def core_modules() -> list[Path]:
    return [p for p in sorted(SRC.rglob("*.py"))
            if p.relative_to(SRC).parts[0] not in FIGURES_ONLY
            and p.name != "detmath.py"]


def test_the_core_uses_only_cpu_independent_arithmetic():
    found = [line for path in core_modules() for line in offences(path)]
    assert not found, ("use sonarnav.detmath (or x * x) instead of:\n  "
                       + "\n  ".join(found))


def test_the_source_check_finds_what_it_forbids(tmp_path, monkeypatch):
    planted = SRC / "_planted_offence_check.py"
    monkeypatch.setattr(sys.modules[__name__], "SRC", tmp_path)
    sample = tmp_path / planted.name
    sample.write_text("import math\nimport numpy as np\n"
                      "a = math.sin(1.0)\nb = np.exp([1.0])\nc = 1.5 ** 2\n"
                      "d = np.ones(2) @ np.ones(2)\ne = 2 ** 10\n"
                      f"f = np.ones(2) @ np.ones(2)  {EXACT_MARK}\n", encoding="utf-8")
    assert [line.split(": ", 1)[1] for line in offences(sample)] == [
        "math.sin", "np.exp", "1.5 ** 2", "np.ones(2) @ np.ones(2) (BLAS)"]


def restricted_environment() -> dict[str, str]:
    """The environment of a CPU without AVX2, AVX-512 or FMA, as far as the libraries
    let a process choose (module docstring)."""
    import numpy._core._multiarray_umath as umath

    present = [f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)]
    env = {"NUMBA_CPU_NAME": "generic"}
    if present:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(present)
    if platform.machine() in ("x86_64", "AMD64"):
        env["GLIBC_TUNABLES"] = ("glibc.cpu.hwcaps=-AVX,-AVX2,-FMA,-FMA4,-AVX512F,"
                                 "-AVX512DQ,-AVX512VL,-AVX512BW")
        env["OPENBLAS_CORETYPE"] = "Prescott"
    return env


FLY_GOLDEN = """
import json, sys
sys.path.insert(0, sys.argv[1])
from golden_episodes import CASES, fingerprint
print(json.dumps([fingerprint(w, p) for w, p in CASES]))
"""


@pytest.mark.slow
def test_golden_episodes_repeat_on_a_cpu_without_avx_or_fma():
    tests = Path(__file__).resolve().parent
    recorded = json.loads((tests / "data" / "golden_episodes.json").read_text("utf-8"))
    env = {**os.environ, **restricted_environment()}
    run = subprocess.run([sys.executable, "-c", FLY_GOLDEN, str(tests)], env=env,
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    flown = json.loads(run.stdout.splitlines()[-1])
    different = [f"{r['world']}/{r['planner']}: " + ", ".join(
        k for k in r if r[k] != f[k]) for r, f in zip(recorded, flown, strict=True) if r != f]
    assert not different, different


LIBM_SUM = "import math; print(hash(tuple(math.sin(i * 0.37) for i in range(20000))))"


def test_restricted_environment_really_restricts():
    """The switches of the restricted run take effect (else it would prove nothing):
    NumPy's exp on its baseline kernel, Numba on the generic CPU, and glibc's sin on its
    variant without FMA, which differs in the last bit from the FMA one somewhere in
    20,000 arguments."""
    import numpy._core._multiarray_umath as umath

    env = {**os.environ, **restricted_environment()}
    probe = ("import numba\n"
             "from numpy.lib.introspect import opt_func_info\n"
             "info = opt_func_info(func_name='^exp$', signature='^d$')['exp']['dd']\n"
             "print(info['current'], numba.config.CPU_NAME)")
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out[0].startswith("baseline") and out[1] == "generic"
    if "GLIBC_TUNABLES" in env and umath.__cpu_features__.get("FMA3"):
        restricted = subprocess.run([sys.executable, "-c", LIBM_SUM], env=env,
                                    capture_output=True, text=True, check=True).stdout
        native = subprocess.run([sys.executable, "-c", LIBM_SUM], capture_output=True,
                                text=True, check=True).stdout
        assert restricted != native
