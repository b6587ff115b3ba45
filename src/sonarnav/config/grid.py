"""``grid``: the certainty grid of chapter 3 (voting and de-voting) and its inverse sensor
models."""

from __future__ import annotations

from dataclasses import dataclass

from sonarnav.config.schema import check_ranges, param, register_group, require

# Inverse sensor models of the certainty grid (``grid.model``).
GRID_MODELS = ("voting", "carving")


@register_group("grid")
@dataclass(frozen=True)
class GridConfig:
    """Certainty grid of chapter 3 (voting and de-voting)."""

    cell_m: float = param(0.15, "m", "cell side (thesis silent): a quarter of the 2 ft beam "
                          "width (vfh-star-global: route.map_cell_m)", 0.02, 2)
    vote_up: int = param(1, "votes", "votes added to each cell on the return arc", 0, 127)
    vote_down: int = param(1, "votes", "votes removed from each cell in front of the arc",
                           0, 127)
    c_max: int = param(20, "votes", "maximum certainty (thesis §3.1)", 1, 127)
    threshold: int = param(10, "votes", "occupied at >= threshold (thesis §3.1)", 1, 127)
    initial: int = param(9, "votes", "initial certainty, just below the threshold: unknown "
                         "(thesis §3.2)", 0, 127)
    # an addition: the thesis de-votes only in front of a return; off in thesis-literal.
    # The brake's "unexplored" test (planner.brake_unknown) does not depend on it: a beam
    # marks the cells it covers as explored either way
    devote_on_miss: bool = param(True, "", "with no return, de-vote the beam out to max "
                                 "range (an addition)")
    # not in the thesis; off by default and in thesis-literal (vfh-star-global: on)
    miss_shadow: bool = param(False, "", "with devote_on_miss: a missed echo de-votes only "
                              "cells a return has voted that no occupied cell hides from the "
                              "sonar (a room behind a wall stays unknown)")
    margin_m: float = param(1.0, "m", "the grid extends this far beyond the world bounds",
                            0, 50)
    model: str = param("voting", "", "inverse sensor model: voting (the thesis's, §3.1–3.2) "
                       "or carving (votes only the part of a return arc not seen free by "
                       "other beams, mapping/carving.py)", choices=GRID_MODELS)
    carve_free: int = param(2, "returns", "carving: an arc cell is no longer voted once seen "
                            "free by at least this many returns' beams ...", 1, 255)
    carve_ratio: int = param(8, "", "... and by at least one per carve_ratio returns that "
                             "voted it", 1, 1000)

    def __post_init__(self) -> None:
        check_ranges(self)
        require(self.threshold <= self.c_max,
                f"grid.threshold must be in (0, c_max={self.c_max}], got {self.threshold!r}")
        require(self.initial <= self.c_max,
                f"grid.initial must be in [0, c_max={self.c_max}], got {self.initial!r}")
        require(self.initial < self.threshold,
                f"grid.initial must be below grid.threshold={self.threshold} (unknown cells "
                f"start just below it, thesis §3.2), got {self.initial!r}")
        require(isinstance(self.carve_free, int) and 1 <= self.carve_free <= 255,
                f"grid.carve_free must be a whole number in [1, 255], got "
                f"{self.carve_free!r}")
        require(isinstance(self.carve_ratio, int) and self.carve_ratio >= 1,
                f"grid.carve_ratio must be a whole number >= 1, got {self.carve_ratio!r}")
