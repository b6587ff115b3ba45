"""Compiled kernels: the one place that configures Numba for the project, and the angle
arithmetic that several kernels share.

``kernel`` compiles a function of plain loops over NumPy arrays and floats with
``numba.njit``: no fast-math (IEEE arithmetic in the written order: LLVM neither
reorders a sum nor fuses a·b + c into an FMA, so a kernel gives the same bits as the
formula-by-formula reference it replaces, which the tests check, and the same bits on
every CPU, ``tests/test_determinism.py``), the GIL released, and the machine code cached
on disk beside the module (or in ``NUMBA_CACHE_DIR``), so only the first run after an
install pays for compilation.
``NUMBA_DISABLE_JIT=1`` runs every kernel as the plain Python it is written in (slow, for
debugging).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypeVar

import numba

F = TypeVar("F", bound=Callable)


def kernel(function: F) -> F:
    """``function`` compiled with the project's Numba settings (module docstring)."""
    return numba.njit(cache=True, nogil=True, fastmath=False)(function)  # type: ignore[return-value]


def inline_kernel(function: F) -> F:
    """A ``kernel`` whose body is copied into every kernel that calls it (Numba's
    ``inline="always"``): for the few-operation helpers of ``detmath``, where a call
    between separately compiled kernels would cost more than the work."""
    return numba.njit(cache=True, nogil=True, fastmath=False,  # type: ignore[return-value]
                      inline="always")(function)


TWO_PI = 2.0 * math.pi


@kernel
def angle_diff(a: float, b: float) -> float:
    """``geometry.angle_diff`` of two floats (rad), compiled: π − ((π − (a − b)) mod 2π),
    in (−π, π], with Python's (and NumPy's) floating-point modulo."""
    return math.pi - (math.pi - (a - b)) % TWO_PI
