"""The typed records a decision of the VFH family carries: what a person wants to look at
afterwards (``Decision.record``), and what the histogram step hands the decision skeleton.

``HistogramRecord`` (every VFH, VFH+ and VFH* decision) holds the ``Histograms`` of
eq. 4.4–4.18 and, when VFH*'s look-ahead ran, a ``SearchRecord``: the tree of
``TreeNode``s and the chosen branch (eq. 4.19–4.24). ``Plan`` is what a planner's
histogram step found. These records sit below the planners that fill them, so that
``histogram_planner``, ``vfh_plus`` and ``vfh_star`` import each other one way only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sonarnav.geometry import Pose


@dataclass(frozen=True, eq=False)
class Histograms:
    """The polar histograms of one decision (arrays of shape (K,), True = blocked).

    ``magnitudes`` float32 (w_s, w_s) cell magnitudes m (4.4); ``primary`` the histogram
    that is thresholded (VFH: smoothed h'_k of 4.6; VFH+: H^p_k of 4.10); ``binary``
    the thresholded one (VFH+: with hysteresis, 4.13); ``masked`` after the turning mask
    (4.18; VFH has none: equal to ``binary``); ``thresholds`` (VFH: one value; VFH+:
    τ_low, τ_high); ``target_sector`` k_t. VFH adds ``density`` (h_k, 4.5); VFH+ adds
    ``limits`` (left and right turn spans, rad) and ``turn_radius`` r_t (m).
    """

    magnitudes: np.ndarray
    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    thresholds: tuple[float, ...]
    target_sector: float
    density: np.ndarray | None = None
    limits: tuple[float, float] | None = None
    turn_radius: float | None = None


@dataclass(frozen=True)
class TreeNode:
    """One node of a recorded search tree: projected ``pose``, ``depth``, costs ``g``
    and ``h`` (sector units), ``parent`` index (−1 at the root), the candidate
    ``sector`` taken at the parent and the step's effective direction (4.23, sector),
    whether it is a ``goal`` node, was ``expanded``, or was left from hover
    (``braked``)."""

    pose: Pose
    depth: int
    g: float
    h: float
    parent: int
    sector: float | None
    effective_sector: float | None
    goal: bool
    expanded: bool
    braked: bool


@dataclass(frozen=True, eq=False)
class SearchRecord:
    """``HistogramRecord.search`` of VFH*: the ``tree``, the chosen branch ``path``
    (node indices root → chosen node), whether the expansion cap was hit
    (``truncated``) and the step length ``step_m`` d_s (m)."""

    tree: tuple[TreeNode, ...]
    path: tuple[int, ...]
    truncated: bool
    step_m: float


@dataclass(frozen=True, eq=False)
class Plan:
    """What a planner's histogram step found: the chosen sector (None = trapped), the
    candidates as (sector, cost), the histograms, and the look-ahead search if one ran
    (VFH*'s ``SearchRecord``)."""

    chosen: float | None
    candidates: list[tuple[float, float]]
    histograms: Histograms
    search: SearchRecord | None = None


@dataclass(frozen=True, eq=False)
class HistogramRecord:
    """``Decision.record`` of the VFH family: everything the inspection figures draw.

    ``pose`` and ``goal`` of the decision; ``resolution`` cell side (m); ``r_obs`` (m,
    4.8); ``speed`` the speed the planner used (m/s); ``escaping`` True while the
    trapped manoeuvre runs; ``chosen_sector`` None when trapped or escaping; the plan's
    ``candidates``, ``histograms`` and ``search``.
    """

    pose: Pose
    goal: tuple[float, float]
    resolution: float
    r_obs: float
    speed: float
    escaping: bool
    chosen_sector: float | None
    candidates: list[tuple[float, float]]
    histograms: Histograms
    search: SearchRecord | None = None
