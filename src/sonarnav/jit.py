"""Compiled kernels: the one place that configures Numba for the project, and the angle
arithmetic that several kernels share.

``kernel`` compiles a function of plain loops over NumPy arrays and floats with
``numba.njit``: no fast-math (IEEE arithmetic in the written order, so a kernel gives the
same bits as the formula-by-formula reference it replaces, which the tests check), the
GIL released, and the machine code cached on disk beside the module (or in
``NUMBA_CACHE_DIR``), so only the first run after an install pays for compilation.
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


TWO_PI = 2.0 * math.pi


@kernel
def angle_diff(a: float, b: float) -> float:
    """``geometry.angle_diff`` of two floats (rad), compiled: π − ((π − (a − b)) mod 2π),
    in (−π, π], with Python's (and NumPy's) floating-point modulo."""
    return math.pi - (math.pi - (a - b)) % TWO_PI
