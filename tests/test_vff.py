import math

import numpy as np
import pytest

from helpers import observe
from sonarnav.config import Config
from sonarnav.geometry import GridGeometry, Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning.vff import VFFConfig, VFFPlanner, repulsive_force


def test_repulsive_force_of_one_cell_eq_4_1():
    # one cell of certainty 10 at (3, 4) cells from the vehicle in an 11 × 11 window:
    # F = exp(−(3² + 4²)/11)·10, pointing from the cell to the vehicle, (−0.6, −0.8)
    window = np.zeros((11, 11), dtype=np.int16)
    window[5 + 4, 5 + 3] = 10
    force = repulsive_force(window, threshold=10)
    magnitude = math.exp(-25 / 11) * 10
    assert force == pytest.approx([-0.6 * magnitude, -0.8 * magnitude])


def test_cells_below_the_threshold_do_not_repel_and_forces_add_eq_4_2():
    window = np.full((11, 11), 9, dtype=np.int16)             # unknown everywhere
    assert repulsive_force(window, threshold=10) == pytest.approx([0.0, 0.0])
    window[5, 5 + 2] = window[5, 5 - 2] = 20                  # symmetric pair cancels
    assert repulsive_force(window, threshold=10) == pytest.approx([0.0, 0.0])


def test_vff_heading_is_the_resultant_eq_4_3():
    # empty map: F = F_a, straight at the goal
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.15, 60, 60))
    config = Config()
    pose = Pose(4.575, 4.575, 0.0)                            # centre of cell (30, 30)
    decision = VFFPlanner(config).decide(observe(grid, pose, (4.575, 8.0)))
    assert decision.command.heading == pytest.approx(math.pi / 2)
    # one obstacle cell 2 cells east adds k_r·e^(−4/33)·20 pointing west
    grid.counts[30, 32] = 20
    decision = VFFPlanner(config).decide(observe(grid, pose, (4.575, 8.0)))
    push = config.group(VFFConfig).repulsion * math.exp(-4 / 33) * 20
    assert decision.command.heading == pytest.approx(math.atan2(1.0, -push))
